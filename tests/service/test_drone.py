"""The drone adapter flying the simulator through the real ``mavsdk`` package (no mocks).

Each test has its own simulated vehicle (at 4x, on a free UDP port) and its own
:class:`Drone`, and waits on the simulator's clock (:func:`sim.testing.sim_sleep`) or on
conditions, never on wall-clock sleeps.
"""

from __future__ import annotations

import asyncio
import contextlib
import itertools
import math
import time
from collections.abc import AsyncIterator, Callable
from dataclasses import dataclass

import pytest
import pytest_asyncio

from service.drone import Drone, DroneSettings
from service.types import CommandRecord, DroneState, Intent
from sim import SimRunner, SimSettings, running
from sim.testing import free_udp_port, sim_sleep

pytestmark = pytest.mark.asyncio

FAST = 4.0  # simulated seconds per wall second


class Vehicle:
    """A simulated vehicle that a test may stop and start again on its port."""

    def __init__(self, port: int):
        self.port = port
        self.sim: SimRunner | None = None
        self._stack = contextlib.ExitStack()

    def start(self) -> SimRunner:
        settings = SimSettings(base_port=self.port, speed=FAST, estimator_ready_s=0.5)
        self.sim = self._stack.enter_context(running(settings))
        return self.sim

    def stop(self) -> None:
        self._stack.close()
        self.sim = None


@dataclass
class Flight:
    vehicle: Vehicle
    drone: Drone

    @property
    def sim(self) -> SimRunner:
        assert self.vehicle.sim is not None
        return self.vehicle.sim


@pytest_asyncio.fixture
async def flight() -> AsyncIterator[Flight]:
    vehicle = Vehicle(free_udp_port())
    vehicle.start()
    d = Drone(f"udpin://0.0.0.0:{vehicle.port}", DroneSettings(action_timeout_s=30.0))
    try:
        await d.start()
        assert await d.wait_connected(10)
        await until(lambda: d.state.health_ok and d.state.home is not None, 10)
        yield Flight(vehicle, d)
    finally:
        await d.close()
        vehicle.stop()


async def until(predicate: Callable[[], bool], timeout: float, what: str = "") -> float:
    """Wall seconds until ``predicate()`` holds (fails the test after ``timeout``)."""
    t0 = time.monotonic()
    while not predicate():
        if time.monotonic() - t0 > timeout:
            raise AssertionError(f"not within {timeout} s: {what}")
        await asyncio.sleep(0.02)
    return time.monotonic() - t0


async def do(drone: Drone, intent: Intent, timeout: float = 30.0) -> CommandRecord:
    """Request ``intent`` and return its record once the worker has finished with it."""
    drone.request(intent)
    await until(lambda: any(c.intent is intent for c in drone.commands), timeout, intent.action)
    return next(c for c in drone.commands if c.intent is intent)


async def airborne(drone: Drone, height: float = 3.0) -> None:
    if not drone.state.in_air:
        record = await do(drone, Intent("take_off", "test", height_m=height))
        assert record.result == "ok", record


def speed(state: DroneState) -> float:
    return math.hypot(*state.velocity_ned) if state.velocity_ned is not None else 0.0


def horizontal(state: DroneState) -> tuple[float, float]:
    assert state.field_ned is not None
    return state.field_ned[0], state.field_ned[1]


async def test_take_off_reaches_the_height(flight: Flight) -> None:
    drone = flight.drone
    assert not drone.state.in_air and not drone.state.armed
    record = await do(drone, Intent("take_off", "alice", height_m=3.0))
    assert record.result == "ok", record
    state = drone.state
    assert state.armed and state.in_air
    assert state.relative_altitude_m == pytest.approx(3.0, abs=0.3)
    again = await do(drone, Intent("take_off", "alice"))
    assert again.result == "refused: already in the air"


async def test_hover_holds_position(flight: Flight) -> None:
    drone = flight.drone
    await airborne(drone)
    record = await do(drone, Intent("hover", "alice"))
    assert record.result == "ok", record
    await sim_sleep(flight.sim, 1.2)
    start = horizontal(drone.state)
    await sim_sleep(flight.sim, 4.0)
    state = drone.state
    assert state.flight_mode == "HOLD"
    assert math.dist(horizontal(state), start) < 0.3
    assert state.relative_altitude_m == pytest.approx(3.0, abs=0.3)


async def test_summon_flies_to_the_target_and_stops_there(flight: Flight) -> None:
    drone = flight.drone
    await airborne(drone)
    target = (6.0, -4.0, -4.0)
    record = await do(drone, Intent("summon", "alice", target_ned=target))
    assert record.result == "ok", record
    assert drone.state.field_ned is not None
    assert math.dist(drone.state.field_ned, target) < 0.5
    await sim_sleep(flight.sim, 2.0)  # stopped: still there 2 s later
    assert drone.state.field_ned is not None
    assert math.dist(drone.state.field_ned, target) < 0.5
    assert drone.state.flight_mode == "HOLD"


async def test_circle_orbits_the_current_position(flight: Flight) -> None:
    drone = flight.drone
    await airborne(drone)
    centre = horizontal(drone.state)
    record = await do(drone, Intent("circle", "alice", radius_m=2.0))
    assert record.result == "ok", record
    assert drone.state.flight_mode == "POSCTL"  # PX4's Orbit as MAVSDK reports it
    await sim_sleep(flight.sim, 6.0)  # out to the circle
    radii, angles = [], []
    for _ in range(25):  # 10 s: ~0.8 turn at 1 m/s on 2 m
        north, east = horizontal(drone.state)
        radii.append(math.hypot(north - centre[0], east - centre[1]))
        angles.append(math.atan2(east - centre[1], north - centre[0]))
        await sim_sleep(flight.sim, 0.4)
    assert 1.6 < min(radii) and max(radii) < 2.5, radii
    turned = abs(sum(math.remainder(b - a, math.tau) for a, b in itertools.pairwise(angles)))
    assert turned > math.pi, turned  # it goes round, not back and forth


async def test_equal_ranks_queue_and_the_newest_waiting_one_wins(flight: Flight) -> None:
    drone = flight.drone
    await airborne(drone)
    running = Intent("summon", "alice", target_ned=(8.0, 8.0, -3.0))
    waiting = Intent("circle", "alice")
    newest = Intent("summon", "alice", target_ned=(2.0, 2.0, -3.0))
    drone.request(running)
    await until(lambda: speed(drone.state) > 0.5, 10, "the summon under way")
    drone.request(waiting)  # the same rank as the running summon: it waits...
    record = await do(drone, newest)  # ...and a newer one of that rank replaces it
    assert record.result == "ok", record
    assert next(c for c in drone.commands if c.intent is running).result == "ok"  # not cut
    assert next(c for c in drone.commands if c.intent is waiting).result == "superseded by summon"


async def test_stop_halts_a_summon_where_hold_alone_does_not(flight: Flight) -> None:
    """PX4 ignores Hold while in Hold, and a goto runs inside Hold (the simulator does the
    same): the stop must brake with a reposition, confirmed in telemetry."""
    drone, sim = flight.drone, flight.sim
    await airborne(drone)
    far = Intent("summon", "alice", target_ned=(-16.0, 0.0, -3.0))
    drone.request(far)
    await until(lambda: speed(drone.state) > 2.0, 20, "moving fast")
    # What the old adapter did: a plain Hold. The vehicle flies on.
    sim.call(lambda: sim.vehicles[0].autopilot.hold())
    await sim_sleep(sim, 1.0)
    assert speed(drone.state) > 1.0
    started = sim.sim_time
    record = await do(drone, Intent("stop", "rest"))
    assert record.result == "ok", record
    assert speed(drone.state) < 0.3
    # Braked, then held still for a second (4 simulated at 4x): docs/sim.md has the times.
    assert sim.sim_time - started < 12.0
    assert next(c for c in drone.commands if c.intent is far).result == "superseded by stop"
    position = drone.state.field_ned
    await sim_sleep(sim, 6.0)  # and it stays where it stopped (creeping its last metre)
    assert drone.state.field_ned is not None and position is not None
    assert math.dist(drone.state.field_ned, position) < 2.0
    assert math.dist(drone.state.field_ned, far.target_ned) > 4.0  # type: ignore[arg-type]
    assert speed(drone.state) < 0.3


async def test_a_hover_halts_a_summon_too(flight: Flight) -> None:
    drone = flight.drone
    await airborne(drone)
    far = Intent("summon", "alice", target_ned=(0.0, 16.0, -3.0))
    drone.request(far)
    await until(lambda: speed(drone.state) > 2.0, 20, "moving fast")
    record = await do(drone, Intent("hover", "safety"))
    assert record.result == "ok" and speed(drone.state) < 0.3
    assert next(c for c in drone.commands if c.intent is far).result == "superseded by hover"


async def test_a_hover_never_cancels_a_land(flight: Flight) -> None:
    drone = flight.drone
    await airborne(drone)
    land = Intent("land", "rest")
    drone.request(land)
    drone.request(Intent("hover", "safety"))  # the stream-loss failsafe, just after
    drone.request(Intent("stop", "zenoh"))  # and a stop: neither may cancel the landing
    record = await until_recorded(drone, land, 60)
    assert record.result == "ok", record
    later = [c for c in drone.commands if c.intent.action in ("hover", "stop")]
    assert [c.result for c in later] == ["superseded: a land is waiting"] * 2
    assert not drone.state.in_air and not drone.state.armed


async def test_a_summon_that_would_pass_over_the_user_is_refused(flight: Flight) -> None:
    drone = flight.drone
    await airborne(drone)
    # The drone is above the origin; the target lies beyond the user: over their head.
    unsafe = Intent("summon", "alice", target_ned=(6.0, 0.0, -3.0), user_ned=(3.0, 0.2, 0.0))
    record = await do(drone, unsafe)
    assert record.result.startswith("refused: the path to (6.0, 0.0, -3.0) would pass 0.2 m")
    assert speed(drone.state) < 0.3


async def test_land_lands_and_disarms(flight: Flight) -> None:
    drone = flight.drone
    await airborne(drone)
    record = await do(drone, Intent("land", "alice"))
    assert record.result == "ok", record
    state = drone.state
    assert not state.in_air and not state.armed
    assert state.relative_altitude_m is not None and abs(state.relative_altitude_m) < 0.2
    summon = await do(drone, Intent("summon", "alice", target_ned=(1.0, 1.0, -2.0)))
    assert summon.result == "refused: not in the air"


async def test_commands_without_a_vehicle_fail_and_stops_wait_for_one() -> None:
    async with Drone(f"udpin://0.0.0.0:{free_udp_port()}") as lonely:
        assert not await lonely.wait_connected(0.3)
        for action in ("take_off", "circle"):  # they move the vehicle: never later
            record = await do(lonely, Intent(action, "alice"), timeout=2)
            assert record.result == "failed: not connected to the vehicle"
        stop = Intent("stop", "rest")
        lonely.request(stop)
        await asyncio.sleep(0.5)
        assert all(c.intent is not stop for c in lonely.commands)  # waiting for a vehicle
        assert not lonely.state.connected
    assert lonely.commands[-1].intent is stop
    assert lonely.commands[-1].result == "failed: the drone adapter closed"


async def test_a_stop_sent_while_the_link_is_down_goes_out_when_it_is_back(
    flight: Flight,
) -> None:
    drone, sim = flight.drone, flight.sim
    await airborne(drone)
    away = Intent("summon", "alice", target_ned=(-20.0, 0.0, -3.0))
    drone.request(away)
    await until(lambda: speed(drone.state) > 1.0, 20, "the summon under way")
    link = sim.links[0]
    link.cut = True  # the radio link drops; the vehicle flies on with its goto
    await until(lambda: not drone.state.connected, 15, "link loss seen")  # MAVSDK: ~3 s
    summon = await until_recorded(drone, away, 5)
    assert summon.result.startswith("failed: link lost"), summon
    stop = Intent("stop", "rest")
    drone.request(stop)
    late = await do(drone, Intent("summon", "alice", target_ned=(0.0, 5.0, -3.0)))
    assert late.result.startswith("superseded: a stop is")  # nothing stale flies later
    assert all(c.intent is not stop for c in drone.commands)  # the stop is waiting
    link.cut = False
    await until(lambda: drone.state.connected, 15, "link back")
    record = await until_recorded(drone, stop, 30)
    assert record.result == "ok", record
    assert speed(drone.state) < 0.3 and drone.state.in_air


async def until_recorded(drone: Drone, intent: Intent, timeout: float) -> CommandRecord:
    await until(lambda: any(c.intent is intent for c in drone.commands), timeout, intent.action)
    return next(c for c in drone.commands if c.intent is intent)


async def test_a_denied_command_is_recorded_with_the_autopilot_result() -> None:
    port = free_udp_port()
    not_ready = SimSettings(base_port=port, speed=FAST, estimator_ready_s=600.0)
    with running(not_ready):
        async with Drone(f"udpin://0.0.0.0:{port}") as early:
            assert await early.wait_connected(10)
            record = await do(early, Intent("take_off", "alice"), timeout=10)
            assert record.result.startswith("failed: arm: COMMAND_DENIED"), record
            assert not early.state.armed
            assert (await do(early, Intent("hover", "alice"))).result == "ok"  # still working


async def test_intents_and_settings_are_checked() -> None:
    with pytest.raises(ValueError, match="unknown action"):
        Intent("flip", "alice")
    with pytest.raises(ValueError, match="positive"):
        DroneSettings(takeoff_height_m=0.0)


async def test_a_bad_url_is_an_error_at_start() -> None:
    with pytest.raises(ConnectionError, match="CONNECTION_URL_INVALID"):
        await Drone("bogus://nowhere").start()


async def test_a_second_flight_from_elsewhere_summons_to_the_right_place(flight: Flight) -> None:
    """PX4 moves home to where the vehicle lands; the local origin stays where it booted.
    Targets in the field frame reach the same spot on every flight, at the same height."""
    drone = flight.drone
    await airborne(drone, 3.0)
    assert (await do(drone, Intent("summon", "alice", target_ned=(6.0, 0.0, -3.0)))).result == "ok"
    assert (await do(drone, Intent("land", "alice"), timeout=60)).result == "ok"
    await until(
        lambda: (
            drone.state.home is not None
            and abs(drone.state.home[0] - drone.state.field_origin[0]) > 3e-5
        ),  # type: ignore[index]
        15,
        "home moved to the landing spot",
    )
    await airborne(drone, 3.0)
    target = (-2.0, 4.0, -3.0)  # field frame
    assert (await do(drone, Intent("summon", "alice", target_ned=target))).result == "ok"
    assert drone.state.field_ned is not None
    assert math.dist(drone.state.field_ned[:2], target[:2]) < 0.5
    assert drone.state.field_ned[2] == pytest.approx(-3.0, abs=0.3)  # no climb
    # The local frame (origin at boot) agrees here, and home is 6 m from both.
    assert drone.state.position_ned is not None
    assert math.dist(drone.state.position_ned[:2], target[:2]) < 0.5


async def test_a_stop_under_way_when_the_link_drops_is_sent_again_when_it_is_back(
    flight: Flight,
) -> None:
    """The link drops just after a stop was sent: its goto times out or the link is lost
    under it. It used to be recorded failed ("goto_location: TIMEOUT", "link lost") and the
    vehicle flew on with its summon; now it goes again when the link is back."""
    drone, sim = flight.drone, flight.sim
    await airborne(drone)
    drone.request(Intent("summon", "alice", target_ned=(-20.0, 0.0, -3.0)))
    await until(lambda: speed(drone.state) > 1.0, 20, "the summon under way")
    link = sim.links[0]
    stop = Intent("stop", "rest")
    drone.request(stop)
    link.cut = True  # at once: the stop's reposition never arrives, or its ACK never returns
    await until(lambda: not drone.state.connected, 15, "link loss seen")
    await sim_sleep(sim, 2.0)
    assert all(c.intent is not stop for c in drone.commands)  # still trying, not failed
    link.cut = False
    record = await until_recorded(drone, stop, 40)
    assert record.result == "ok", record
    assert speed(drone.state) < 0.3 and drone.state.in_air


async def test_every_record_reaches_on_command_and_running_waiting_show_the_queue(
    flight: Flight,
) -> None:
    drone = flight.drone
    seen: list[CommandRecord] = []
    drone.on_command = seen.append
    assert drone.running is None and drone.waiting is None
    refused = await do(drone, Intent("land", "test"))
    assert refused.result.startswith("refused: on the ground")
    take_off = Intent("take_off", "test", height_m=2.0)
    drone.request(take_off)
    await until(lambda: drone.running is take_off, 5, "take-off running")
    hover = Intent("hover", "test")
    drone.request(hover)  # waits for the take-off (docs/safety.md)
    assert drone.running is take_off and drone.waiting is hover
    await until(lambda: any(c.intent is hover for c in drone.commands), 30, "the hover")
    assert seen == drone.commands and [c.intent for c in seen] == [refused.intent, take_off, hover]

    def broken(record: CommandRecord) -> None:
        raise RuntimeError("a listener's bug")

    drone.on_command = broken  # the worker goes on without it
    landed = await do(drone, Intent("land", "test"))
    assert landed.result == "ok" and not drone.state.armed
