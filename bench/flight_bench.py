"""The drone adapter flying a vehicle as the service flies it, timed and measured.

One flight through :class:`service.drone.Drone` exactly as the service flies it, then the
whole service with a scripted person (the mime session):

* take off to 3 m;
* a vehicle holding with no command, watched as a stop is (its wander: PX4 SITL's reported
  position wanders 0.3-1.2 m over 12 s while it holds, the scale of any back-travel after
  rest);
* **stops at 1, 2, 3 and 4 m/s**: a summon, and a stop the moment the vehicle passes the
  speed (still accelerating, as a stop during a summon usually is): the distance it goes on,
  how far it comes back while braking (the furthest point minus the nearest after it, until
  it is at rest) and including 8 s of holding after that, the time until it is slower than
  0.3 m/s for good, the commands the brake sent; then a hover the same way at 3 m/s;
* a summon towards a user 8 m away (aimed 3.5 m short, as the safety gate aims it): time,
  and the closest the vehicle came to the user until 5 s after it arrived;
* land until disarmed (how far it drifted on the way down), a second flight from the
  landing spot (PX4 moved home there) summoned to a field-frame target (error, height
  gained), the closest approach to the user over both flights;
* the mime session (:func:`cli.demo.fly_session`): the service, a scripted person
  8 m north of the take-off miming take-off, hover, circle, summon and land in real time
  over Zenoh: whether every mime was commanded, and the closest approach to the user.

Against the built-in simulator by default (``make bench``), or any MAVSDK vehicle::

    python -m bench.flight_bench                                   # the simulator at 1x
    ip netns exec px4ns python -m bench.flight_bench --vehicle udpin://127.0.0.1:14540

(PX4 SITL cannot run in CI: ``docs/sim.md`` has the PX4 figures beside the simulator's.)
Times are wall seconds at 1x; distances horizontal, in the field frame.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import math
import time

from bench import px4_sitl_rows
from service.drone import Drone, DroneSettings
from service.types import CommandRecord, Intent

COMMAND = "python -m bench.flight_bench"
STOP_SPEEDS = (1.0, 2.0, 3.0, 4.0)
SETTLED = 0.3  # m/s: at rest below this (for 1 s, judged from positions)
SPEED_WINDOW_S = 0.5
AFTER_REST_S = 8.0  # a brake is watched this long after the vehicle is at rest...
WATCH_S = 25.0  # ...and this long at most
USER_AWAY_M = 8.0  # the user stands this far from the drone when summoned
SUMMON_SHORT_M = 3.5  # the safety gate aims a summon this short of the user


class Excursion:
    """A braking vehicle along its course at the brake: how far it goes on, how far it comes
    back (the furthest point minus the nearest after it: :attr:`back_braking` until it is at
    rest, the reversal of a brake; :attr:`back` until the watch ends, with the hold's wander),
    and when it is at rest.

    At rest: moving less than :data:`SETTLED` over the last :data:`SPEED_WINDOW_S`, judged
    from positions (the velocity PX4 SITL reports in a steady hover wanders 0.2-0.3 m/s),
    for 1 s. Watched until :data:`AFTER_REST_S` after that (a vehicle pulled back to an aim it
    overshot comes back slowly, 0.1-0.2 m/s for seconds), :data:`WATCH_S` at most; the time
    to rest is NaN if it never was."""

    def __init__(self, origin: tuple[float, float], course: tuple[float, float], started: float):
        self.origin, self.course, self.started = origin, course, started
        self.furthest = self.back = self.back_braking = 0.0
        self.samples: list[tuple[float, float, float]] = []  # t, north, east
        self.rest = math.nan
        self._slow_since: float | None = None

    def update(self, north: float, east: float, now: float) -> bool:
        """Take a position; True once watched long enough."""
        along = (north - self.origin[0]) * self.course[0] + (east - self.origin[1]) * self.course[1]
        self.furthest = max(self.furthest, along)
        self.back = max(self.back, self.furthest - along)
        if math.isnan(self.rest):
            self.back_braking = self.back
        self.samples.append((now, north, east))
        old = next(s for s in self.samples if now - s[0] <= SPEED_WINDOW_S)
        moving = math.hypot(north - old[1], east - old[2]) / SPEED_WINDOW_S
        span = now - old[0] >= 0.8 * SPEED_WINDOW_S
        if moving >= SETTLED or not span:
            self._slow_since = None
        elif self._slow_since is None:
            self._slow_since = now
        if math.isnan(self.rest) and self._slow_since is not None and now - self._slow_since >= 1.0:
            self.rest = self._slow_since - self.started
        at_rest = not math.isnan(self.rest) and now - self.started - self.rest >= AFTER_REST_S
        return at_rest or now - self.started > WATCH_S


def _speed(drone: Drone) -> float:
    v = drone.state.velocity_ned
    return math.hypot(v[0], v[1]) if v is not None else math.inf


def _here(drone: Drone) -> tuple[float, float]:
    position = drone.state.field_ned
    assert position is not None
    return position[0], position[1]


async def _until(predicate, timeout: float) -> float:
    started = time.monotonic()
    while not predicate():
        if time.monotonic() - started > timeout:
            raise TimeoutError
        await asyncio.sleep(0.02)
    return time.monotonic() - started


async def _done(drone: Drone, intent: Intent, timeout: float = 120.0) -> CommandRecord:
    """The record of ``intent`` once the adapter has finished with it."""
    await _until(lambda: any(c.intent is intent for c in drone.commands), timeout)
    return next(c for c in drone.commands if c.intent is intent)


async def _do(drone: Drone, intent: Intent, timeout: float = 120.0) -> CommandRecord:
    drone.request(intent)
    record = await _done(drone, intent, timeout)
    assert record.result == "ok", record
    return record


async def _brake_at(drone: Drone, action: str, speed: float, north: float) -> dict[str, float]:
    """Summon ``north`` metres and ``action`` (stop or hover) as it passes ``speed``."""
    here = drone.state.field_ned
    assert here is not None
    summon = Intent("summon", "bench", target_ned=(here[0] + north, here[1], here[2]))
    drone.request(summon)
    try:
        await _until(lambda: _speed(drone) >= speed, 60)
    except TimeoutError:
        raise TimeoutError(f"never {speed} m/s: {drone.commands[-3:]}") from None
    at, origin, sent = _speed(drone), _here(drone), drone.brake_commands
    vn, ve, _ = drone.state.velocity_ned  # type: ignore[misc]
    course = (vn / math.hypot(vn, ve), ve / math.hypot(vn, ve))
    halt = Intent(action, "bench")
    started = time.monotonic()
    drone.request(halt)
    watch = Excursion(origin, course, started)
    while not watch.update(*_here(drone), time.monotonic()):
        await asyncio.sleep(0.02)
    record = await _done(drone, halt)
    assert record.result == "ok", record
    return {
        "speed": at,
        "on": watch.furthest,
        "back": watch.back,
        "back_braking": watch.back_braking,
        "rest": watch.rest,
        "commands": float(drone.brake_commands - sent),
    }


async def _holding_wander(drone: Drone) -> float:
    """The back-travel of a vehicle holding with no command, watched as a stop is, along
    the stops' line (north and south; the larger): the baseline of their back-travel."""
    here, started = _here(drone), time.monotonic()
    watches = [Excursion(here, course, started) for course in ((1.0, 0.0), (-1.0, 0.0))]
    while not all([w.update(*_here(drone), time.monotonic()) for w in watches]):
        await asyncio.sleep(0.02)
    return max(w.back for w in watches)


class Closest:
    """The least horizontal distance from the vehicle to ``user`` while it watches."""

    def __init__(self, drone: Drone, user: tuple[float, float, float]):
        self.drone, self.user, self.least = drone, user, math.inf
        self._task = asyncio.create_task(self._watch())

    async def _watch(self) -> None:
        while True:
            position = self.drone.state.field_ned
            if position is not None:
                gap = math.hypot(position[0] - self.user[0], position[1] - self.user[1])
                self.least = min(self.least, gap)
            await asyncio.sleep(0.02)

    async def stop(self) -> float:
        self._task.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await self._task
        return self.least


async def fly(url: str) -> dict[str, float]:
    """The flight; wall seconds and metres."""
    numbers: dict[str, float] = {}
    async with Drone(url, DroneSettings(action_timeout_s=120.0)) as drone:
        await drone.wait_connected(30)
        await _until(lambda: drone.state.health_ok and drone.state.field_ned is not None, 60)
        started = time.monotonic()
        await _do(drone, Intent("take_off", "bench", height_m=3.0))
        numbers["take_off"] = time.monotonic() - started
        numbers["holding_back"] = await _holding_wander(drone)
        north = 30.0  # PX4 reaches 3.9 m/s on 16 m
        for speed in STOP_SPEEDS:
            for key, value in (await _brake_at(drone, "stop", speed, north)).items():
                numbers[f"stop{speed:g}_{key}"] = value
            north = -north
        for key, value in (await _brake_at(drone, "hover", 3.0, north)).items():
            numbers[f"hover_{key}"] = value
        # A summon towards a user 8 m away, aimed 3.5 m short of them as the gate aims it.
        n, e = _here(drone)
        height = drone.state.field_ned[2]  # type: ignore[index]
        user = (n + USER_AWAY_M, e, 0.0)
        aim = (user[0] - SUMMON_SHORT_M, e, height)
        closest = Closest(drone, user)
        record = await _do(drone, Intent("summon", "bench", target_ned=aim, user_ned=user))
        numbers["summon"] = record.duration_s
        await asyncio.sleep(5.0)  # PX4 creeps on after its aim, then holds
        numbers["summon_closest"] = closest.least
        landing_spot = _here(drone)
        started = time.monotonic()
        await _do(drone, Intent("land", "bench"))
        numbers["land"] = time.monotonic() - started
        numbers["land_drift"] = math.dist(_here(drone), landing_spot)
        # A second flight from where it landed: a field-frame target must be reached as is.
        await asyncio.sleep(3.0)
        started = time.monotonic()
        await _do(drone, Intent("take_off", "bench", height_m=3.0))
        numbers["take_off_2"] = time.monotonic() - started
        target = (landing_spot[0] - 6.0, landing_spot[1] + 4.0, -3.0)
        await _do(drone, Intent("summon", "bench", target_ned=target, user_ned=user))
        state = drone.state
        assert state.field_ned is not None
        numbers["second_error"] = math.dist(state.field_ned[:2], target[:2])
        numbers["second_climb"] = -(state.field_ned[2] - target[2])
        await _do(drone, Intent("land", "bench"))
        numbers["closest"] = await closest.stop()
    return numbers


def _rows(numbers: dict[str, float], vehicle: str, command: str) -> list[dict]:
    def row(quantity: str, key: str, unit: str, digits: int = 1) -> dict:
        value = f"{numbers[key]:.{digits}f}"
        return {
            "quantity": f"{quantity} [{vehicle}]",
            "value": value,
            "unit": unit,
            "command": command,
        }

    rows = [
        row("take-off to 3 m (until holding at the height)", "take_off", "s"),
        row("holding, no command: back-travel as a stop's (its wander)", "holding_back", "m", 2),
    ]
    for speed in STOP_SPEEDS:
        k = f"stop{speed:g}"
        at = f"stop at {speed:g} m/s (passing it, {numbers[f'{k}_speed']:.1f} m/s)"
        rows += [
            row(f"{at}: distance on", f"{k}_on", "m", 2),
            row(f"{at}: back-travel while braking (until at rest)", f"{k}_back_braking", "m", 2),
            row(f"{at}: back-travel until 8 s after rest (with the wander)", f"{k}_back", "m", 2),
            row(f"{at}: time to < 0.3 m/s", f"{k}_rest", "s"),
            row(f"{at}: brake actions sent (1: no second one)", f"{k}_commands", "", 0),
        ]
    rows += [
        row("hover at 3 m/s: distance on", "hover_on", "m", 2),
        row("hover at 3 m/s: back-travel while braking", "hover_back_braking", "m", 2),
        row("hover at 3 m/s: back-travel until 8 s after rest", "hover_back", "m", 2),
        row("hover at 3 m/s: time to < 0.3 m/s", "hover_rest", "s"),
        row("summon towards a user 8 m away, aimed 3.5 m short (until stopped)", "summon", "s"),
        row("  ... closest approach to the user (until 5 s after)", "summon_closest", "m", 2),
        row("land from 3 m until disarmed", "land", "s"),
        row("  ... drift on the way down", "land_drift", "m", 2),
        row("second flight from the landing spot: take-off", "take_off_2", "s"),
        row("second flight from the landing spot: summon error", "second_error", "m", 2),
        row("second flight from the landing spot: height gained", "second_climb", "m", 2),
        row("closest approach to the user over both flights", "closest", "m", 2),
    ]
    session = numbers.get("session_commanded")
    if session is not None:
        rows += [
            row(
                "mime session: mimes commanded in order, each ok (of 5)", "session_commanded", "", 0
            ),
            row("mime session: closest approach to the user", "session_closest", "m", 2),
            row("mime session: take-off mimed to holding at 3 m", "session_take_off", "s"),
        ]
    return rows


@contextlib.contextmanager
def vehicle_under_test(vehicle: str | None, command: str):
    """``(url, name, command)`` of the vehicle to fly: ``vehicle``, or the built-in
    simulator at real time while the block runs."""
    from sim import SimSettings, running
    from sim.testing import free_udp_port

    if vehicle is not None:
        yield vehicle, "vehicle", f"{command} --vehicle {vehicle}"
        return
    port = free_udp_port()
    with running(SimSettings(base_port=port, speed=1.0)):
        yield f"udpin://127.0.0.1:{port}", "sim", command


def measure(quick: bool = False, vehicle: str | None = None) -> list[dict]:
    from cli.demo import fly_session

    with vehicle_under_test(vehicle, COMMAND) as (url, name, command):
        numbers = asyncio.run(fly(url))
        print({k: round(v, 2) for k, v in numbers.items()}, flush=True)  # kept if the rest fails
        if not quick:
            session = fly_session(url)
            numbers["session_commanded"] = float(session.commanded)
            numbers["session_closest"] = session.closest_m
            numbers["session_take_off"] = session.take_off_s
    rows = _rows(numbers, name, command)
    return rows + (px4_sitl_rows("flight_bench") if vehicle is None else [])


def main() -> int:
    from bench import table

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the flight only, no session")
    parser.add_argument("--vehicle", help="MAVSDK URL of a vehicle to fly instead of the sim")
    args = parser.parse_args()
    print(table(measure(args.quick, args.vehicle)), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
