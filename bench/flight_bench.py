"""Issue 9's numbers: the service's drone adapter flying a vehicle, timed and checked.

One session, flown through :class:`service.drone.Drone` exactly as the service flies it:
take off to 3 m; summon 16 m and stop 2.3 s into it (time to standstill); summon again and
hover into it; land (until disarmed); take off again from where it landed (PX4 has moved
home there) and summon to a field-frame target (how far from it, how much height gained).

Against the built-in simulator by default (``make bench``), or any MAVSDK vehicle::

    python -m bench.flight_bench                                   # the simulator at 1x
    ip netns exec px4ns python -m bench.flight_bench --vehicle udpin://0.0.0.0:14540  # PX4

(PX4 SITL cannot run in CI: ``docs/sim.md`` has the PX4 figures beside the simulator's.)
Times are wall seconds at 1x.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import math
import time

from service.drone import Drone, DroneSettings
from service.types import Intent

COMMAND = "python -m bench.flight_bench"


def _speed(drone: Drone) -> float:
    v = drone.state.velocity_ned
    return math.hypot(*v) if v is not None else math.inf


async def _until(predicate, timeout: float) -> float:
    started = time.monotonic()
    while not predicate():
        if time.monotonic() - started > timeout:
            raise TimeoutError
        await asyncio.sleep(0.02)
    return time.monotonic() - started


async def _done(drone: Drone, intent: Intent, timeout: float = 90.0):
    """The record of ``intent`` once the adapter has finished with it."""
    await _until(lambda: any(c.intent is intent for c in drone.commands), timeout)
    return next(c for c in drone.commands if c.intent is intent)


async def _do(drone: Drone, intent: Intent, timeout: float = 90.0):
    drone.request(intent)
    return await _done(drone, intent, timeout)


async def _halt_a_summon(drone: Drone, action: str, north: float) -> dict[str, float]:
    """Summon 16 m along ``north`` and, 2.3 s in, ``action`` (stop or hover)."""
    here = drone.state.field_ned
    assert here is not None
    target = (here[0] + north, here[1], here[2])
    summon = Intent("summon", "bench", target_ned=target)
    drone.request(summon)
    await _until(lambda: _speed(drone) > 0.5, 30)
    await asyncio.sleep(2.3)
    peak = _speed(drone)
    stopped_at = drone.state.field_ned
    started = time.monotonic()
    halt = Intent(action, "bench")
    drone.request(halt)
    slow = await _until(lambda: _speed(drone) < 0.3, 30)
    record = await _done(drone, halt)
    assert record.result == "ok", record
    assert stopped_at is not None and drone.state.field_ned is not None
    return {
        "speed": peak,
        "standstill": slow,
        "confirmed": time.monotonic() - started,
        "beyond": math.dist(drone.state.field_ned[:2], stopped_at[:2]),
        "short": math.dist(drone.state.field_ned[:2], target[:2]),
    }


async def fly(url: str) -> dict[str, float]:
    """The session; wall seconds and metres."""
    numbers: dict[str, float] = {}
    async with Drone(url, DroneSettings(action_timeout_s=90.0)) as drone:
        await drone.wait_connected(30)
        await _until(lambda: drone.state.health_ok and drone.state.field_ned is not None, 60)
        started = time.monotonic()
        assert (await _do(drone, Intent("take_off", "bench", height_m=3.0))).result == "ok"
        numbers["take_off"] = time.monotonic() - started
        for action, north in (("stop", -16.0), ("hover", 16.0)):
            for key, value in (await _halt_a_summon(drone, action, north)).items():
                numbers[f"{action}_{key}"] = value
        here = drone.state.field_ned
        assert here is not None
        summon = Intent("summon", "bench", target_ned=(here[0] + 8.0, here[1], here[2]))
        record = await _do(drone, summon)
        assert record.result == "ok", record
        numbers["summon_8m"] = record.duration_s
        landing_spot = drone.state.field_ned
        started = time.monotonic()
        assert (await _do(drone, Intent("land", "bench"))).result == "ok"
        numbers["land"] = time.monotonic() - started
        # A second flight from where it landed: a field-frame target must be reached as is.
        await asyncio.sleep(3.0)
        assert (await _do(drone, Intent("take_off", "bench", height_m=3.0))).result == "ok"
        assert landing_spot is not None
        target = (landing_spot[0] - 6.0, landing_spot[1] + 4.0, -3.0)
        record = await _do(drone, Intent("summon", "bench", target_ned=target))
        assert record.result == "ok", record
        state = drone.state
        assert state.field_ned is not None
        numbers["second_error"] = math.dist(state.field_ned[:2], target[:2])
        numbers["second_climb"] = -(state.field_ned[2] - target[2])
        assert (await _do(drone, Intent("land", "bench"))).result == "ok"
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

    return [
        row("take-off to 3 m (until holding at the height)", "take_off", "s"),
        row("stop during a summon: speed when stopped", "stop_speed", "m/s"),
        row("stop during a summon: time to standstill (< 0.3 m/s)", "stop_standstill", "s"),
        row("stop during a summon: until the adapter confirmed it", "stop_confirmed", "s"),
        row("stop during a summon: distance flown after the stop", "stop_beyond", "m"),
        row("hover during a summon: time to standstill", "hover_standstill", "s"),
        row("hover during a summon: distance flown after the hover", "hover_beyond", "m"),
        row("summon 8 m (until stopped within 0.5 m)", "summon_8m", "s"),
        row("land from 3 m until disarmed", "land", "s"),
        row("second flight from the landing spot: summon error", "second_error", "m", 2),
        row("second flight from the landing spot: height gained", "second_climb", "m", 2),
    ]


def measure(quick: bool = False, vehicle: str | None = None) -> list[dict]:
    from sim import SimSettings, running
    from sim.testing import free_udp_port

    with contextlib.ExitStack() as stack:
        if vehicle is None:
            port = free_udp_port()
            stack.enter_context(running(SimSettings(base_port=port, speed=1.0)))
            url, name, command = f"udpin://0.0.0.0:{port}", "sim", COMMAND
        else:
            url, name, command = vehicle, "vehicle", f"{COMMAND} --vehicle {vehicle}"
        numbers = asyncio.run(fly(url))
    return _rows(numbers, name, command)


def main() -> int:
    from bench import table

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--vehicle", help="MAVSDK URL of a vehicle to fly instead of the sim")
    args = parser.parse_args()
    print(table(measure(args.quick, args.vehicle)), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
