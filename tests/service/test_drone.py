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
    for _ in range(35):  # 14 s: ~0.75 turn at the 0.69 m/s flown on 2 m (PX4: 0.6-0.9 m/s)
        north, east = horizontal(drone.state)
        radii.append(math.hypot(north - centre[0], east - centre[1]))
        angles.append(math.atan2(east - centre[1], north - centre[0]))
        await sim_sleep(flight.sim, 0.4)
    assert 1.6 < min(radii) and max(radii) < 2.5, radii
    turned = abs(sum(math.remainder(b - a, math.tau) for a, b in itertools.pairwise(angles)))
    assert turned > math.pi, turned  # it goes round, not back and forth


async def test_wishes_to_move_queue_in_the_order_mimed(flight: Flight) -> None:
    drone = flight.drone
    await airborne(drone)
    running = Intent("summon", "alice", target_ned=(6.0, 6.0, -3.0))
    circle = Intent("circle", "alice")
    newest = Intent("summon", "alice", target_ned=(2.0, 2.0, -3.0))
    drone.request(running)
    await until(lambda: speed(drone.state) > 0.5, 10, "the summon under way")
    drone.request(circle)  # the same rank as the running summon: it waits...
    drone.request(newest)  # ...and so does the next one, after it
    assert drone.queue == [circle, newest]
    record = await do(drone, newest, timeout=60)
    assert record.result == "ok", record
    earlier = [next(c for c in drone.commands if c.intent is i).result for i in (running, circle)]
    assert earlier == ["ok", "ok"], earlier


async def test_mimes_made_during_a_long_take_off_are_each_carried_out(flight: Flight) -> None:
    """PX4 took 13.3 s to take off and the scripted person mimed hover and circle meanwhile:
    the circle was dropped ("superseded: a hover is waiting") in both runs. Now both wait
    for the take-off and are carried out in the order mimed."""
    drone = flight.drone
    take_off = Intent("take_off", "alice", height_m=3.0)
    hover, circle = Intent("hover", "alice"), Intent("circle", "alice")
    drone.request(take_off)
    await until(lambda: drone.running is take_off, 5, "the take-off under way")
    drone.request(hover)
    drone.request(circle)
    assert drone.running is take_off and drone.queue == [hover, circle]
    record = await until_recorded(drone, circle, 60)
    results = [next(c for c in drone.commands if c.intent is i).result for i in (take_off, hover)]
    assert results == ["ok", "ok"] and record.result == "ok", (results, record)


def along(drone: Drone, origin: tuple[float, float], course: tuple[float, float]) -> float:
    """Metres travelled from ``origin`` along the unit vector ``course`` (field frame)."""
    north, east = horizontal(drone.state)
    return (north - origin[0]) * course[0] + (east - origin[1]) * course[1]


async def brake_and_watch(flight: Flight, action: str, seconds: float = 10.0):
    """Brake with ``action`` now; (record, metres on, metres back, brake commands sent),
    along the course at the stop, watched for ``seconds`` of simulated time."""
    drone, sim = flight.drone, flight.sim
    assert drone.state.velocity_ned is not None
    vn, ve, _ = drone.state.velocity_ned
    course = (vn / math.hypot(vn, ve), ve / math.hypot(vn, ve))
    origin, sent = horizontal(drone.state), drone.brake_commands
    stop = Intent(action, "rest")
    drone.request(stop)
    furthest = back = 0.0
    ends = sim.sim_time + seconds
    while sim.sim_time < ends:
        here = along(drone, origin, course)
        furthest = max(furthest, here)
        back = max(back, furthest - here)
        await asyncio.sleep(0.02)
    record = await until_recorded(drone, stop, 30)
    return record, furthest, back, drone.brake_commands - sent


async def test_stop_halts_a_summon_where_hold_alone_does_not(flight: Flight) -> None:
    """PX4 ignores Hold while in Hold, and a goto runs inside Hold (the simulator does the
    same). The stop enters Hold afresh (an instant of Offboard first): one command, no
    travel back. The old stop (a reposition to a rest point 1.2-1.6 m ahead) overshot
    its aim on PX4 and flew back 2.9-3.5 m; the simulator now does the same to it."""
    drone, sim = flight.drone, flight.sim
    await airborne(drone)
    far = Intent("summon", "alice", target_ned=(-16.0, 0.0, -3.0))
    drone.request(far)
    await until(lambda: speed(drone.state) > 3.0, 20, "moving fast")
    # What the first adapter did: a plain Hold. The vehicle flies on.
    sim.call(lambda: sim.vehicles[0].autopilot.hold())
    await sim_sleep(sim, 0.5)
    assert speed(drone.state) > 2.5
    record, on, back, commands = await brake_and_watch(flight, "stop")
    assert record.result == "ok", record
    assert next(c for c in drone.commands if c.intent is far).result == "superseded by stop"
    assert 1.0 < on < 7.0 and back <= 0.3, (on, back)  # PX4 SITL from 3.9 m/s: 5.5 m, 0.02 m
    assert commands == 1  # no second command needed
    assert speed(drone.state) < 0.3 and sim.vehicles[0].autopilot.mode.name == "HOLD"


async def test_a_stop_two_seconds_into_a_summon_stops_while_still_accelerating(
    flight: Flight,
) -> None:
    """Two seconds into a summon the vehicle is still speeding up (PX4: 1.3-1.6 m/s at the
    stop, 2.3-2.7 one second after, 4.9-5.4 m travelled and 2-3 m back)."""
    drone, sim = flight.drone, flight.sim
    await airborne(drone)
    drone.request(Intent("summon", "alice", target_ned=(16.0, 0.0, -3.0)))
    await until(lambda: speed(drone.state) > 0.5, 20, "the summon under way")
    await sim_sleep(sim, 2.0)
    record, on, back, commands = await brake_and_watch(flight, "stop")
    assert record.result == "ok" and commands == 1, record
    assert on < 6.0 and back <= 0.3, (on, back)


async def test_a_stop_during_a_take_off_stops_the_climb(flight: Flight) -> None:
    drone, sim = flight.drone, flight.sim
    climb = Intent("take_off", "alice", height_m=6.0)
    drone.request(climb)
    await until(lambda: (drone.state.relative_altitude_m or 0.0) > 1.5, 30, "climbing")
    record = await do(drone, Intent("stop", "rest"))
    assert record.result == "ok", record
    assert next(c for c in drone.commands if c.intent is climb).result == "superseded by stop"
    height = drone.state.relative_altitude_m
    await sim_sleep(sim, 4.0)
    assert height is not None and drone.state.relative_altitude_m is not None
    assert (
        drone.state.relative_altitude_m < 4.0
        and abs(drone.state.relative_altitude_m - height) < 1.0
    )


async def test_stop_and_hold_is_the_one_call_that_brakes(flight: Flight) -> None:
    drone = flight.drone
    await airborne(drone)
    drone.request(Intent("summon", "alice", target_ned=(0.0, 12.0, -3.0)))
    await until(lambda: speed(drone.state) > 2.0, 20, "moving fast")
    record = await drone.stop_and_hold("SIGTERM", timeout=30)
    assert record is not None and record.result == "ok" and record.intent.source == "SIGTERM"
    assert speed(drone.state) < 0.3
    land = Intent("land", "rest")
    drone.request(land)
    refused = await drone.stop_and_hold("SIGTERM", timeout=5)  # a landing goes on
    assert refused is not None and refused.result.startswith("superseded: a land is")


async def test_a_vehicle_that_refuses_offboard_is_braked_by_repositions() -> None:
    """No Offboard (here: the simulator's COM_OF_LOSS_T at 0, so no setpoint is ever recent
    enough): the stop brakes to where PX4's trajectory can stop, then holds where the
    vehicle turns. It still stops, with three commands, and comes back a little more
    (PX4 SITL: 0.1-0.5 m)."""
    port = free_udp_port()
    settings = SimSettings(
        base_port=port,
        speed=FAST,
        estimator_ready_s=0.5,
        offboard_loss_timeout_s=0.0,
    )
    with running(settings) as sim:
        async with Drone(f"udpin://0.0.0.0:{port}", DroneSettings(action_timeout_s=30)) as d:
            assert await d.wait_connected(10)
            await until(lambda: d.state.health_ok and d.state.home is not None, 10)
            flight = Flight(Vehicle(port), d)
            flight.vehicle.sim = sim
            await airborne(d)
            d.request(Intent("summon", "alice", target_ned=(16.0, 0.0, -3.0)))
            await until(lambda: speed(d.state) > 3.0, 20, "moving fast")
            record, on, back, commands = await brake_and_watch(flight, "stop")
            assert record.result == "ok", record
            # Still accelerating to its cruise speed: PX4 SITL went 7.0-8.3 m from 3.8-4 m/s.
            assert on < 10.5 and back <= 0.6 and commands == 3, (on, back, commands)


async def test_a_summon_that_would_come_to_rest_inside_the_safety_distance_brakes(
    flight: Flight,
) -> None:
    """A vehicle that comes on faster than it can stop short of the user is braked (here
    one predicted to run far past its trajectory: brake_lag_s 3 s)."""
    drone = flight.drone
    drone.settings = DroneSettings(action_timeout_s=30.0, brake_lag_s=3.0)
    await airborne(drone)
    summon = Intent("summon", "alice", target_ned=(8.0, 0.0, -3.0), user_ned=(10.5, 0.0, 0.0))
    record = await do(drone, summon)
    assert record.result.startswith("failed: braked: it would have come to rest"), record
    assert speed(drone.state) < 0.3
    north, east = horizontal(drone.state)
    assert math.hypot(north - 10.5, east) > 2.0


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
