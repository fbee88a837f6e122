"""The simulator flown by the real ``mavsdk`` package over UDP on loopback (no mocks).

Each test starts its own vehicle on a free port and runs it faster than real time where
MAVSDK tolerates it (commands are acknowledged at once and heartbeats flow in wall time).
"""

from __future__ import annotations

import asyncio
import math

import pytest
from mavsdk.asyncio.plugins.action import ActionError, ActionResult, OrbitYawBehavior
from mavsdk.asyncio.plugins.offboard import VelocityNedYaw
from mavsdk.asyncio.plugins.telemetry import FlightMode, LandedState

from service.testing import poll_until
from sim import SimSettings, running
from sim.testing import ground_station, sim_sleep, wait_for

FAST = 4.0  # simulated seconds per wall second


def settings(port: int, **overrides) -> SimSettings:
    return SimSettings(base_port=port, speed=FAST, estimator_ready_s=0.5, **overrides)


def test_full_flight_arm_takeoff_hold_goto_offboard_orbit_land_disarm(port):
    async def flight(sim) -> None:
        async with ground_station(sim.connection_urls[0]) as gs:
            tel, act, off = gs.telemetry, gs.action, gs.offboard
            await wait_for(tel.subscribe_health_all_ok(), bool, 10)
            assert await tel.landed_state() == LandedState.ON_GROUND
            await act.set_takeoff_altitude(4.0)
            assert await act.get_takeoff_altitude() == pytest.approx(4.0)

            await act.arm()
            await wait_for(tel.subscribe_armed(), bool, 5)
            await act.takeoff()
            await wait_for(tel.subscribe_flight_mode(), lambda m: m == FlightMode.TAKEOFF, 5)
            await wait_for(tel.subscribe_flight_mode(), lambda m: m == FlightMode.HOLD, 20)
            # As PX4: Takeoff hands over to Hold short of the altitude (at 3 of 4 m here),
            # and Hold climbs the rest slowly.
            position = await tel.position()
            assert 2.8 < position.relative_altitude_m < 3.9
            await wait_for(
                tel.subscribe_position(), lambda p: abs(p.relative_altitude_m - 4.0) < 0.1, 30
            )
            assert await tel.in_air()

            await act.hold()
            await sim_sleep(sim, 4.0)
            pv = await tel.position_velocity_ned()
            assert math.hypot(pv.position.north_m, pv.position.east_m) < 0.2
            assert pv.position.down_m == pytest.approx(-4.0, abs=0.2)

            home = await tel.home()
            north, east = 15.0, -5.0
            lat = home.latitude_deg + math.degrees(north / 6378137.0)
            lon = home.longitude_deg + math.degrees(
                east / (6378137.0 * math.cos(math.radians(home.latitude_deg)))
            )
            await act.goto_location(lat, lon, home.absolute_altitude_m + 6.0, 0.0)
            pv = await wait_for(
                tel.subscribe_position_velocity_ned(),
                lambda p: (
                    math.hypot(p.position.north_m - north, p.position.east_m - east) < 0.3
                    and abs(p.position.down_m + 6.0) < 0.3
                ),
                20,
            )
            assert await tel.flight_mode() == FlightMode.HOLD  # goto stays in Hold

            await off.set_velocity_ned(VelocityNedYaw(0.0, 2.0, 0.0, 90.0))
            await off.start()
            await wait_for(tel.subscribe_flight_mode(), lambda m: m == FlightMode.OFFBOARD, 5)
            await sim_sleep(sim, 6.0)
            velocity = await tel.velocity_ned()
            assert velocity.east_m_s == pytest.approx(1.8, abs=0.25)  # PX4: ~1.6 of 2
            assert abs(velocity.north_m_s) < 0.25
            await off.stop()
            await wait_for(tel.subscribe_flight_mode(), lambda m: m == FlightMode.HOLD, 5)
            await sim_sleep(sim, 4.0)  # brake and settle

            here = await tel.position()
            centre = (await tel.position_velocity_ned()).position
            await act.do_orbit(
                5.0,
                2.0,
                OrbitYawBehavior.HOLD_FRONT_TO_CIRCLE_CENTER,
                here.latitude_deg,
                here.longitude_deg,
                here.absolute_altitude_m,
            )
            await wait_for(tel.subscribe_flight_mode(), lambda m: m == FlightMode.POSCTL, 5)
            await sim_sleep(sim, 12.0)  # out to the circle and around
            radii = []
            for _ in range(10):
                p = (await tel.position_velocity_ned()).position
                radii.append(math.hypot(p.north_m - centre.north_m, p.east_m - centre.east_m))
                assert p.down_m == pytest.approx(centre.down_m, abs=0.3)  # level circle
                await sim_sleep(sim, 0.4)
            assert 4.6 < min(radii) and max(radii) < 5.5, radii

            await act.land()
            await wait_for(tel.subscribe_flight_mode(), lambda m: m == FlightMode.LAND, 5)
            await wait_for(tel.subscribe_landed_state(), lambda s: s == LandedState.ON_GROUND, 30)
            await wait_for(tel.subscribe_armed(), lambda armed: not armed, 10)
            position = await tel.position()
            assert abs(position.relative_altitude_m) < 0.1
            assert not await tel.in_air()

    with running(settings(port)) as sim:
        asyncio.run(flight(sim))
        assert sim.vehicles[0].state.on_ground


def test_denied_and_unsupported_commands_are_acknowledged(port):
    async def flight(url: str) -> None:
        async with ground_station(url) as gs:
            with pytest.raises(ActionError) as denied:
                await gs.action.arm()  # the estimator is not ready yet
            assert denied.value.result == ActionResult.COMMAND_DENIED
            with pytest.raises(ActionError) as unsupported:
                await gs.action.reboot()
            assert unsupported.value.result == ActionResult.UNSUPPORTED
            with pytest.raises(ActionError) as not_flying:
                await gs.action.return_to_launch()
            assert not_flying.value.result == ActionResult.COMMAND_DENIED
            status = await gs.telemetry.status_text()
            assert status.text.startswith(("Arming denied", "Return denied"))

    with running(SimSettings(base_port=port, speed=1.0, estimator_ready_s=30.0)) as sim:
        asyncio.run(flight(sim.connection_urls[0]))
        assert sim.links[0].commands.unsupported_commands >= 1


def test_kill_in_flight_drops_the_vehicle(port):
    async def flight(url: str) -> None:
        async with ground_station(url) as gs:
            tel, act = gs.telemetry, gs.action
            await wait_for(tel.subscribe_health_all_ok(), bool, 10)
            await act.arm()
            await act.takeoff()
            await wait_for(tel.subscribe_position(), lambda p: p.relative_altitude_m > 3.0, 20)
            await act.kill()
            await wait_for(tel.subscribe_armed(), lambda armed: not armed, 5)
            await wait_for(tel.subscribe_position(), lambda p: p.relative_altitude_m < 0.1, 10)

    with running(settings(port)) as sim:
        asyncio.run(flight(sim.connection_urls[0]))


def test_two_vehicles_at_once(port):
    async def fly_both(urls: list[str]) -> None:
        async with ground_station(urls[0]) as one, ground_station(urls[1]) as two:
            assert await one.system.get_system_id() == 7
            assert await two.system.get_system_id() == 8
            for gs in (one, two):
                await wait_for(gs.telemetry.subscribe_health_all_ok(), bool, 10)
            await one.action.set_takeoff_altitude(3.0)
            await two.action.set_takeoff_altitude(6.0)
            for gs in (one, two):
                await gs.action.arm()
                await gs.action.takeoff()
            for gs, height in ((one, 3.0), (two, 6.0)):
                await wait_for(
                    gs.telemetry.subscribe_position(),
                    lambda p, h=height: abs(p.relative_altitude_m - h) < 0.2,
                    20,
                )
            p1, p2 = await one.telemetry.position(), await two.telemetry.position()
            assert p2.longitude_deg > p1.longitude_deg  # the second starts 3 m east

    with running(settings(port, vehicles=2, sysid=7)) as sim:
        urls = sim.connection_urls
        asyncio.run(fly_both(urls))
        heights = [v.state.height for v in sim.vehicles]
        assert heights == pytest.approx([3.0, 6.0], abs=0.25)


def test_lost_ground_station_link_returns_to_launch(port):
    async def take_off_then_vanish(url: str) -> None:
        async with ground_station(url) as gs:
            tel, act = gs.telemetry, gs.action
            await wait_for(tel.subscribe_health_all_ok(), bool, 10)
            await act.arm()
            await act.takeoff()
            await wait_for(tel.subscribe_flight_mode(), lambda m: m == FlightMode.HOLD, 20)
        # Leaving the block destroys MAVSDK: its heartbeats stop.

    overrides = {"gcs_loss_timeout_s": 1.5, "gcs_loss_action": "rtl"}
    with running(settings(port, **overrides)) as sim:
        asyncio.run(take_off_then_vanish(sim.connection_urls[0]))
        ap = sim.vehicles[0].autopilot
        assert poll_until(lambda: ap.mode.name == "RTL", 20.0)
        assert ap.failsafe
