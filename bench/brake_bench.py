"""PX4's ways to brake a goto, each measured at 1, 2, 3 and 4 m/s (issue 18).

A vehicle flies a long goto (DO_REPOSITION with the ground speed asked) until it cruises
at the speed, then is braked one way; the furthest it goes along its course, how far it
comes back (furthest point minus the nearest after it, until 8 s after it is at rest), the
time until it is slower than 0.3 m/s for good, and the commands the way needs:

=====================  ========================================================================
way                    what is sent
=====================  ========================================================================
hold                   Hold (DO_SET_MODE) while the goto runs in Hold
pause_continue         MAV_CMD_DO_PAUSE_CONTINUE, pause
pause                  DO_REPOSITION with no position, altitude or yaw: PX4 aims at its own
                       stop point (v^2 / 2a + 0.6 v)
reposition             DO_REPOSITION to where PX4's trajectory can stop from the speed and
                       acceleration (service.braking.trajectory_stop, MPC_ACC_HOR and
                       MPC_JERK_AUTO read from the vehicle)
reposition_anchor      the same, then a DO_REPOSITION where it turns
offboard_zero          Offboard with a zero velocity setpoint (streamed), Hold once at rest
offboard_acceleration  Offboard, an acceleration setpoint against the course, Hold at 1 m/s
hold_afresh            one zero-acceleration setpoint, Offboard, Hold 0.1 s later: the
                       service's stop (service.vehicle_link.VehicleLink.hold_afresh)
=====================  ========================================================================

    python -m bench.brake_bench                                     # the simulator at 1x
    ip netns exec px4ns python -m bench.brake_bench --vehicle udpin://127.0.0.1:14540

``make bench`` flies it on the simulator (~20 minutes) and adds the PX4 SITL rows recorded
in ``bench/px4_sitl.json``; ``docs/safety.md`` has both tables.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import math
import time

from bench.flight_bench import Excursion, _until
from service.braking import BrakingLimits, trajectory_stop
from service.frames import FieldFrame

COMMAND = "python -m bench.brake_bench"
WAYS = (
    "hold",
    "pause_continue",
    "pause",
    "reposition",
    "reposition_anchor",
    "offboard_zero",
    "offboard_acceleration",
    "hold_afresh",
)
SPEEDS = (1.0, 2.0, 3.0, 4.0)
SETTLED = 0.3
INT32_MAX = 2**31 - 1


class Vehicle:
    """A MAVSDK ground station with the plugins the ways need, and the latest telemetry."""

    def __init__(self, system, mavsdk_types):
        m = mavsdk_types
        self.action = m.ActionAsync(system)
        self.telemetry = m.TelemetryAsync(system)
        self.offboard = m.OffboardAsync(system)
        self.direct = m.MavlinkDirectAsync(system)
        self.param = m.ParamAsync(system)
        self.m = m
        self.position: tuple[float, float, float] | None = None  # lat, lon, alt AMSL
        self.velocity = (0.0, 0.0)
        self.mode = ""
        self.samples: list[tuple[float, float, float]] = []  # t, vn, ve
        self.tasks: list[asyncio.Task] = []

    async def start(self) -> None:
        async def follow(stream, apply) -> None:
            async for item in stream:
                apply(item)

        def position(p) -> None:
            self.position = (p.latitude_deg, p.longitude_deg, p.absolute_altitude_m)

        def velocity(pv) -> None:
            self.velocity = (pv.velocity.north_m_s, pv.velocity.east_m_s)
            self.samples.append((time.monotonic(), *self.velocity))
            del self.samples[:-30]

        def mode(value) -> None:
            self.mode = value.name

        for stream, apply in (
            (self.telemetry.subscribe_position(), position),
            (self.telemetry.subscribe_position_velocity_ned(), velocity),
            (self.telemetry.subscribe_flight_mode(), mode),
        ):
            self.tasks.append(asyncio.create_task(follow(stream, apply)))
        with contextlib.suppress(Exception):
            await self.telemetry.set_rate_position_velocity_ned(50.0)

    @property
    def speed(self) -> float:
        return math.hypot(*self.velocity)

    def acceleration(self, along: tuple[float, float]) -> float:
        recent = [s for s in self.samples if self.samples[-1][0] - s[0] <= 0.3]
        if len(recent) < 3 or recent[-1][0] - recent[0][0] <= 0:
            return 0.0
        dt = recent[-1][0] - recent[0][0]
        dv = (recent[-1][1] - recent[0][1], recent[-1][2] - recent[0][2])
        return (dv[0] * along[0] + dv[1] * along[1]) / dt

    async def command(self, name: str, command: int, params, x=None, y=None, z=None) -> int:
        """COMMAND_LONG (or COMMAND_INT with x, y, z) through MAVSDK; its MAV_RESULT."""
        fields: dict = {"target_system": 1, "target_component": 1, "command": command}
        values = [None if isinstance(p, float) and math.isnan(p) else p for p in params]
        fields.update({f"param{i + 1}": v for i, v in enumerate(values)})
        if name == "COMMAND_INT":
            fields.update({"frame": 0, "current": 0, "autocontinue": 0, "x": x, "y": y})
            fields["z"] = None if z is None or math.isnan(z) else z
        else:
            fields["confirmation"] = 0
        message = self.m.MavlinkMessage(name, 0, 0, 1, 1, json.dumps(fields))
        ack = await self.direct.send_command(message)
        return json.loads(ack.fields_json).get("result", -1) if ack.fields_json else -1

    async def goto(self, point, speed: float = -1.0) -> int:
        lat, lon, alt = point
        params = [speed, 1.0, 0.0, math.nan]
        return await self.command(
            "COMMAND_INT", 192, params, round(lat * 1e7), round(lon * 1e7), alt
        )


async def brake(vehicle: Vehicle, way: str, limits: BrakingLimits) -> int:
    """Brake ``way`` now; the number of commands it took."""
    v = vehicle
    speed = v.speed
    course = (v.velocity[0] / speed, v.velocity[1] / speed)
    m = v.m
    if way == "hold":
        await v.action.hold()
        return 1
    if way == "pause_continue":
        await v.command("COMMAND_LONG", 193, [0.0] + [0.0] * 6)
        return 1
    if way == "pause":
        await v.command("COMMAND_INT", 192, [-1.0, 1.0, 0.0, math.nan], INT32_MAX, INT32_MAX)
        return 1
    if way.startswith("reposition"):
        ahead = trajectory_stop(speed, v.acceleration(course), limits)
        assert v.position is not None
        await v.goto(FieldFrame(v.position).to_global((course[0] * ahead, course[1] * ahead, 0)))
        if way == "reposition":
            return 1
        await _until(lambda: v.velocity[0] * course[0] + v.velocity[1] * course[1] < SETTLED, 15)
        assert v.position is not None
        await v.goto(v.position)
        return 2
    if way == "offboard_zero":
        await v.offboard.set_velocity_ned(m.VelocityNedYaw(0.0, 0.0, 0.0, 0.0))
        await v.offboard.start()
        await _until(lambda: v.speed < SETTLED, 30)
        await v.offboard.stop()
        return 2
    if way == "offboard_acceleration":
        a = limits.acceleration
        await v.offboard.set_acceleration_ned(m.AccelerationNed(-a * course[0], -a * course[1], 0))
        await v.offboard.start()
        switch = min(1.0, 0.5 * speed)
        await _until(lambda: v.velocity[0] * course[0] + v.velocity[1] * course[1] < switch, 10)
        await v.offboard.stop()
        return 2
    if way == "hold_afresh":
        setpoint = {
            "target_system": 1,
            "target_component": 1,
            "time_boot_ms": 0,
            "coordinate_frame": 1,
            "type_mask": 0b110000111111,
            **{f: 0.0 for f in ("x", "y", "z", "vx", "vy", "vz", "afx", "afy", "afz")},
            "yaw": 0.0,
            "yaw_rate": 0.0,
        }
        message = m.MavlinkMessage(
            "SET_POSITION_TARGET_LOCAL_NED", 0, 0, 1, 1, json.dumps(setpoint)
        )
        await v.direct.send_message(message)
        await v.command("COMMAND_LONG", 176, [1.0, 6.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        for _ in range(3):  # as VehicleLink.hold_afresh: again once in Offboard
            await v.direct.send_message(message)
            await asyncio.sleep(0.1 / 3)
        await v.action.hold()
        return 2
    raise ValueError(f"unknown way {way!r}")


async def trial(v: Vehicle, way: str, speed: float, north: float, limits) -> dict:
    assert v.position is not None
    await v.goto(FieldFrame(v.position).to_global((north, 0.0, 0.0)), speed)
    steady = None
    started = time.monotonic()
    while steady is None or time.monotonic() - steady < 0.5:  # cruising at the speed
        steady = (steady or time.monotonic()) if abs(v.speed - speed) < 0.25 else None
        if time.monotonic() - started > 30:
            break
        await asyncio.sleep(0.02)
    at, origin = v.speed, FieldFrame(v.position)
    course = (v.velocity[0] / at, v.velocity[1] / at)
    stopped_at = time.monotonic()
    task = asyncio.create_task(brake(v, way, limits))
    watch = Excursion((0.0, 0.0), course, stopped_at)
    while not watch.update(*origin.to_ned(v.position)[:2], time.monotonic()):
        await asyncio.sleep(0.02)
    with contextlib.suppress(TimeoutError):
        await asyncio.wait_for(asyncio.shield(task), 10.0)
    commands = task.result() if task.done() and not task.exception() else -1
    if not task.done():
        task.cancel()
    furthest, back, rest = watch.furthest, watch.back, watch.rest
    # Whatever the way did, make sure the vehicle holds before the next one.
    await v.command("COMMAND_INT", 192, [-1.0, 1.0, 0.0, math.nan], INT32_MAX, INT32_MAX)
    with contextlib.suppress(TimeoutError):
        await _until(lambda: v.speed < 0.2, 20)
    await asyncio.sleep(2.0)
    return {
        "way": way,
        "speed": at,
        "on": furthest,
        "back": back,
        "rest": rest,
        "commands": commands,
    }


def _mavsdk():
    from types import SimpleNamespace

    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins import offboard
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.mavlink_direct import MavlinkDirectAsync
    from mavsdk.asyncio.plugins.param import ParamAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
    from mavsdk.plugins.mavlink_direct import MavlinkMessage

    return SimpleNamespace(
        ComponentType=ComponentType,
        Configuration=Configuration,
        Mavsdk=Mavsdk,
        ActionAsync=ActionAsync,
        TelemetryAsync=TelemetryAsync,
        OffboardAsync=offboard.OffboardAsync,
        AccelerationNed=offboard.AccelerationNed,
        VelocityNedYaw=offboard.VelocityNedYaw,
        MavlinkDirectAsync=MavlinkDirectAsync,
        MavlinkMessage=MavlinkMessage,
        ParamAsync=ParamAsync,
    )


async def wander(v: Vehicle, seconds: float = 10.0) -> dict:
    """How far a holding vehicle wanders with no command: the baseline of back-travel."""
    assert v.position is not None
    origin = FieldFrame(v.position)
    points = []
    ends = time.monotonic() + seconds
    while time.monotonic() < ends:
        points.append(origin.to_ned(v.position)[:2])
        await asyncio.sleep(0.02)
    spread = max(math.dist(a, b) for a in points[::10] for b in points[::10])
    return {"way": "none (holding)", "speed": v.speed, "on": spread, "back": math.nan,
            "rest": math.nan, "commands": 0}  # fmt: skip


async def fly(url: str, ways=WAYS, speeds=SPEEDS) -> list[dict]:
    m = _mavsdk()
    config = m.Configuration.create_with_component_type(m.ComponentType.GROUND_STATION)
    results = []
    async with m.Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(url)
        system = await mavsdk.first_autopilot(30.0)
        v = Vehicle(system, m)
        await v.start()
        parameters = {}
        for name in ("MPC_ACC_HOR", "MPC_JERK_AUTO"):
            with contextlib.suppress(Exception):
                parameters[name] = await v.param.get_param_float(name)
        limits = BrakingLimits.from_parameters(parameters)
        while not await v.telemetry.health_all_ok():
            await asyncio.sleep(0.5)
        await v.action.set_takeoff_altitude(3.0)
        await v.action.arm()
        await v.action.takeoff()
        await _until(lambda: v.mode == "HOLD" and v.position is not None, 60)
        await asyncio.sleep(3.0)
        results.append(await wander(v))
        print(json.dumps(results[-1]), flush=True)
        north = 60.0
        for way in ways:
            for speed in speeds:
                result = await trial(v, way, speed, north, limits)
                print(json.dumps(result), flush=True)
                results.append(result)
                north = -north
        await v.action.land()
    return results


def _rows(results: list[dict], vehicle: str, command: str) -> list[dict]:
    rows = []
    for r in results:
        if r["commands"] == 0:
            rows.append({"quantity": f"holding, no command: wander over 10 s [{vehicle}]",
                         "value": f"{r['on']:.2f}", "unit": "m", "command": command})  # fmt: skip
            continue
        where = f"{r['way']} from {r['speed']:.1f} m/s [{vehicle}]"
        for quantity, key, unit, digits in (
            ("distance on", "on", "m", 2),
            ("back-travel", "back", "m", 2),
            ("time to < 0.3 m/s", "rest", "s", 1),
            ("commands", "commands", "", 0),
        ):
            value = f"{r[key]:.{digits}f}"
            rows.append({"quantity": f"{where}: {quantity}", "value": value, "unit": unit,
                         "command": command})  # fmt: skip
    return rows


def measure(
    quick: bool = False, vehicle: str | None = None, ways=WAYS, speeds=SPEEDS
) -> list[dict]:
    """The ways at the speeds (``quick``: at 2 and 4 m/s), and the recorded PX4 rows."""
    from bench import px4_sitl_rows
    from bench.flight_bench import vehicle_under_test

    speeds = (2.0, 4.0) if quick else speeds
    with vehicle_under_test(vehicle, COMMAND) as (url, name, command):
        rows = _rows(asyncio.run(fly(url, ways, speeds)), name, command)
    return rows + (px4_sitl_rows("brake_bench") if vehicle is None else [])


def main() -> int:
    from bench import table

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vehicle", help="MAVSDK URL of a vehicle to fly instead of the sim")
    parser.add_argument("--ways", default=",".join(WAYS))
    parser.add_argument("--speeds", default=",".join(f"{s:g}" for s in SPEEDS))
    args = parser.parse_args()
    ways = tuple(w for w in args.ways.split(",") if w)
    speeds = tuple(float(s) for s in args.speeds.split(","))
    print(table(measure(False, args.vehicle, ways, speeds)), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
