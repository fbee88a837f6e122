"""The simulator behaves as PX4 SITL did where the service depends on it (flown by the real
``mavsdk`` package; the PX4 figures are ``../shared/docs/px4-sitl.md``, the table of sim vs
PX4 is ``docs/sim.md``). Durations are measured on the simulator's clock."""

from __future__ import annotations

import asyncio
import math

import pytest
from mavsdk.asyncio.plugins.action import OrbitYawBehavior
from mavsdk.asyncio.plugins.telemetry import FlightMode

from service.frames import FieldFrame
from service.testing import poll_until
from sim import SimSettings, running
from sim.testing import ground_station, sim_sleep, wait_for

FAST = 4.0


def settings(port: int, **overrides) -> SimSettings:
    return SimSettings(base_port=port, speed=FAST, estimator_ready_s=0.5, **overrides)


async def take_off(gs, height: float = 3.0) -> None:
    await wait_for(gs.telemetry.subscribe_health_all_ok(), bool, 10)
    await gs.action.set_takeoff_altitude(height)
    await gs.action.arm()
    await gs.action.takeoff()
    await wait_for(
        gs.telemetry.subscribe_position(), lambda p: abs(p.relative_altitude_m - height) < 0.1, 60
    )


async def here(gs) -> tuple[float, float, float]:
    p = await gs.telemetry.position()
    return (p.latitude_deg, p.longitude_deg, p.absolute_altitude_m)


def test_hold_while_in_hold_does_not_stop_a_goto(port):
    """PX4 ignores a switch to the mode it is in, and a goto runs inside Hold."""

    async def flight(sim) -> None:
        async with ground_station(sim.connection_urls[0]) as gs:
            await take_off(gs)
            field = FieldFrame(await here(gs))
            lat, lon, alt = field.to_global((15.0, 0.0, 0.0))
            await gs.action.goto_location(lat, lon, alt, math.nan)
            await wait_for(gs.telemetry.subscribe_velocity_ned(), lambda v: v.north_m_s > 1.5, 20)
            await gs.action.hold()
            assert await gs.telemetry.flight_mode() == FlightMode.HOLD
            await sim_sleep(sim, 2.0)
            assert (await gs.telemetry.velocity_ned()).north_m_s > 1.0  # still going
            await wait_for(
                gs.telemetry.subscribe_position(),
                lambda p: field.to_ned((p.latitude_deg, p.longitude_deg, alt))[0] > 14.0,
                40,
            )

    with running(settings(port)) as sim:
        asyncio.run(flight(sim))


def test_home_is_set_at_arming_and_follows_the_disarmed_vehicle_the_local_origin_stays(port):
    async def flight(sim) -> None:
        async with ground_station(sim.connection_urls[0]) as gs:
            boot_home = await wait_for(
                gs.telemetry.subscribe_home(), lambda h: math.isfinite(h.latitude_deg), 10
            )
            await take_off(gs)
            field = FieldFrame(await here(gs))
            lat, lon, alt = field.to_global((10.0, 0.0, 0.0))
            await gs.action.goto_location(lat, lon, alt, math.nan)
            await wait_for(
                gs.telemetry.subscribe_position_velocity_ned(),
                lambda pv: (
                    abs(pv.position.north_m - 10.0) < 0.3 and abs(pv.velocity.north_m_s) < 0.2
                ),
                60,
            )
            flying_home = await gs.telemetry.home()
            assert flying_home.latitude_deg == pytest.approx(boot_home.latitude_deg, abs=1e-7)
            await gs.action.land()
            await wait_for(gs.telemetry.subscribe_armed(), lambda armed: not armed, 90)
            await sim_sleep(sim, 3.0)  # home is sent every 2 s
            moved = await gs.telemetry.home()
            north = FieldFrame((boot_home.latitude_deg, boot_home.longitude_deg, 0.0)).to_ned(
                (moved.latitude_deg, moved.longitude_deg, 0.0)
            )[0]
            # home came along after the landing (which drifts on a little, as PX4's did)
            assert north == pytest.approx(10.0, abs=0.8)
            # ...while the local frame keeps its origin where the vehicle booted.
            local = (await gs.telemetry.position_velocity_ned()).position
            assert local.north_m == pytest.approx(10.0, abs=0.8)

    with running(settings(port)) as sim:
        asyncio.run(flight(sim))


def test_take_off_and_land_take_as_long_as_on_px4(port):
    """PX4 SITL: take-off to 3 m 7.4-12.5 s; land from 3 m until disarmed 11-23 s. (The
    hand-over to Hold at 2.25 m is pinned in-process: at 4x, the 1 Hz heartbeat shows a mode
    up to 4 simulated seconds late.)"""

    async def flight(sim) -> dict[str, float]:
        times: dict[str, float] = {}
        async with ground_station(sim.connection_urls[0]) as gs:
            await wait_for(gs.telemetry.subscribe_health_all_ok(), bool, 10)
            await gs.action.set_takeoff_altitude(3.0)
            start = sim.sim_time
            await gs.action.arm()
            await gs.action.takeoff()
            await wait_for(
                gs.telemetry.subscribe_position_velocity_ned(),
                lambda pv: abs(pv.position.down_m + 3.0) < 0.3 and abs(pv.velocity.down_m_s) < 0.3,
                60,
            )
            times["take_off"] = sim.sim_time - start
            await sim_sleep(sim, 4.0)
            start = sim.sim_time
            await gs.action.land()
            await wait_for(gs.telemetry.subscribe_armed(), lambda armed: not armed, 120)
            times["land"] = sim.sim_time - start
        return times

    with running(settings(port)) as sim:
        times = asyncio.run(flight(sim))
    assert 7.4 <= times["take_off"] <= 12.5, times
    assert 11.0 <= times["land"] <= 23.0, times


def test_orbit_is_flown_slower_than_asked_and_its_mode_shows_in_the_1_hz_heartbeat(port):
    async def flight(sim) -> float:
        async with ground_station(sim.connection_urls[0]) as gs:
            await take_off(gs)
            lat, lon, alt = await here(gs)
            behaviour = OrbitYawBehavior.HOLD_FRONT_TO_CIRCLE_CENTER
            await gs.action.do_orbit(2.0, 1.0, behaviour, lat, lon, alt)
            await wait_for(
                gs.telemetry.subscribe_flight_mode(), lambda m: m == FlightMode.POSCTL, 5
            )
            await sim_sleep(sim, 8.0)
            speeds = []
            for _ in range(20):
                v = await gs.telemetry.velocity_ned()
                speeds.append(math.hypot(v.north_m_s, v.east_m_s))
                await sim_sleep(sim, 0.5)
            return sum(speeds) / len(speeds)

    with running(settings(port)) as sim:
        heartbeats = []
        link = sim.links[0]
        original = link.telemetry.send_message

        def counting(msg_id: int) -> bool:
            if msg_id == 0:  # HEARTBEAT
                heartbeats.append(sim.vehicles[0].autopilot.mode)
            return original(msg_id)

        link.telemetry.send_message = counting  # type: ignore[method-assign]
        flown = asyncio.run(flight(sim))
        wall = sim.sim_time / FAST
    assert 0.6 <= flown <= 0.9, flown  # PX4: 0.6-0.9 m/s for 1 m/s asked
    # One heartbeat a wall second, whatever changed in between (mode changes included).
    assert len(heartbeats) <= wall + 2, (len(heartbeats), wall)


def test_losing_the_ground_station_does_nothing_by_default(port):
    """PX4's default NAV_DLL_ACT = 0: it says so and keeps holding."""

    async def take_off_then_vanish(url: str) -> None:
        async with ground_station(url) as gs:
            await take_off(gs)

    overrides = {"gcs_loss_timeout_s": 1.5}
    with running(settings(port, **overrides)) as sim:
        asyncio.run(take_off_then_vanish(sim.connection_urls[0]))
        ap = sim.vehicles[0].autopilot
        assert poll_until(lambda: ap.gcs_lost, 20.0)
        asyncio.run(sim_sleep(sim, 8.0))
        assert ap.mode.name == "HOLD" and ap.armed and not ap.landed
        assert not ap.failsafe
    assert ap.config.gcs_loss_action == "none"
