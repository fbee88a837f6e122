"""Issue 4's numbers: the simulator's speed, its hover error, MAVSDK action timings, and the
recogniser trained on flown (``sim record``) versus synthetic behaviour libraries.

Run: ``python -m bench.sim_bench`` (``--quick`` flies the MAVSDK part at 4x instead of 1x).
"""

from __future__ import annotations

import asyncio
import math
import time

import numpy as np

from sim import SimSettings, SimulatedVehicle, VehicleConfig, running
from sim.testing import free_udp_port, ground_station, wait_for

COMMAND = "python -m bench.sim_bench"


def _row(quantity: str, value, unit: str) -> dict:
    return {"quantity": quantity, "value": value, "unit": unit, "command": COMMAND}


def sim_speed(seconds: float = 120.0) -> list[dict]:
    """Simulated seconds per wall second, free-running, in-process and over UDP."""
    rows = []
    for noise in (False, True):
        vehicle = SimulatedVehicle(VehicleConfig(noise=noise, wind=(2.0, 0.0), wind_gust=0.5))
        vehicle.place_in_air(0.0, 0.0, 5.0)
        vehicle.autopilot.orbit(5.0, 2.0)  # exercise every loop, not a trivial hover
        started = time.perf_counter()
        vehicle.advance(seconds)
        ratio = seconds / (time.perf_counter() - started)
        label = "with noise + wind" if noise else "wind only"
        rows.append(
            _row(f"sim speed in-process, 250 Hz physics, 1 vehicle ({label})", f"{ratio:.0f}", "x")
        )
    port = free_udp_port()
    with running(SimSettings(base_port=port, speed=0.0, estimator_ready_s=0.0)) as sim:
        time.sleep(3.0)
        ratio = sim.sim_time / (time.monotonic() - sim.wall_started)
    rows.append(_row("sim speed over UDP (speed=0, telemetry streaming)", f"{ratio:.0f}", "x"))
    return rows


def hover_error(seconds: float = 60.0) -> list[dict]:
    """RMS distance of the true position from the hold point, after 5 s of settling."""
    cases = {
        "still air, perfect estimate": VehicleConfig(),
        "estimator noise + drift": VehicleConfig(noise=True, seed=1),
        "noise + 3 m/s wind, 1 m/s gusts": VehicleConfig(
            noise=True, wind=(3.0, 0.0), wind_gust=1.0, seed=1
        ),
    }
    rows = []
    for name, config in cases.items():
        vehicle = SimulatedVehicle(config)
        vehicle.place_in_air(0.0, 0.0, 5.0)
        target = np.array(vehicle.autopilot._target)
        vehicle.advance(5.0)
        errors = []
        for _ in range(int(seconds * 10)):
            vehicle.advance(0.1)
            errors.append(np.array(vehicle.state.position) - target)
        e = np.array(errors)
        horizontal = math.sqrt(np.mean(np.sum(e[:, :2] ** 2, axis=1)))
        vertical = math.sqrt(np.mean(e[:, 2] ** 2))
        rows.append(
            _row(
                f"steady hover RMS error at 5 m, {name} (horizontal / vertical)",
                f"{horizontal:.3f} / {vertical:.3f}",
                "m",
            )
        )
    return rows


async def _mavsdk_timings(url: str) -> dict[str, float]:
    """Wall seconds of each MAVSDK step, end to end (call until the state is observed)."""
    timings: dict[str, float] = {}
    t = time.monotonic()

    def lap(name: str) -> None:
        nonlocal t
        now = time.monotonic()
        timings[name] = now - t
        t = now

    async with ground_station(url, timeout=30.0) as gs:
        lap("connect + discover (first_autopilot)")
        tel, act, off = gs.telemetry, gs.action, gs.offboard
        await wait_for(tel.subscribe_health_all_ok(), bool, 30)
        lap("health_all_ok (from discovery; estimator ready at 3.5 s)")
        await act.arm()
        await wait_for(tel.subscribe_armed(), bool, 10)
        lap("arm (call until armed in telemetry)")
        await act.takeoff()
        await wait_for(tel.subscribe_position(), lambda p: p.relative_altitude_m > 4.5, 60)
        lap("takeoff to 4.5 m (PX4 SITL: 6-8 s)")
        await wait_for(tel.subscribe_flight_mode(), lambda m: m.name == "HOLD", 60)
        lap("  ... then until Hold at 5 m")
        home = await tel.home()
        lat = home.latitude_deg + math.degrees(10.0 / 6378137.0)
        await act.goto_location(lat, home.longitude_deg, home.absolute_altitude_m + 5.0, 0.0)
        await wait_for(
            tel.subscribe_position_velocity_ned(),
            lambda p: abs(p.position.north_m - 10.0) < 0.3 and abs(p.velocity.north_m_s) < 0.2,
            60,
        )
        lap("goto 10 m north (until within 0.3 m, stopped)")
        from mavsdk.asyncio.plugins.offboard import VelocityNedYaw

        await off.set_velocity_ned(VelocityNedYaw(2.0, 0.0, 0.0, 0.0))
        await off.start()
        lap("offboard start (call)")
        await wait_for(tel.subscribe_velocity_ned(), lambda v: v.north_m_s > 1.6, 30)
        lap("offboard 2 m/s north: until 1.6 m/s (PX4: reached ~1.6)")
        await off.stop()
        await asyncio.sleep(2.0)
        centre = (await tel.position_velocity_ned()).position
        here = await tel.position()
        t = time.monotonic()
        await act.do_orbit(
            5.0, 2.0, 0, here.latitude_deg, here.longitude_deg, here.absolute_altitude_m
        )
        settled_since = None
        while True:
            p = (await tel.position_velocity_ned()).position
            radius = math.hypot(p.north_m - centre.north_m, p.east_m - centre.east_m)
            if 4.9 <= radius <= 5.5:
                settled_since = settled_since or time.monotonic()
                if time.monotonic() - settled_since > 2.0:
                    break
            else:
                settled_since = None
            await asyncio.sleep(0.05)
        timings["orbit 5 m at 2 m/s: until radius in 4.9-5.5 m (PX4: ~4 s)"] = settled_since - t
        t = time.monotonic()
        await act.land()
        await wait_for(tel.subscribe_armed(), lambda armed: not armed, 120)
        lap("land from 5 m + auto-disarm (PX4 SITL: 13-15 s)")
    return timings


def mavsdk_actions(speed: float = 1.0) -> list[dict]:
    port = free_udp_port()
    settings = SimSettings(base_port=port, speed=speed, estimator_ready_s=3.5)
    with running(settings) as sim:
        timings = asyncio.run(_mavsdk_timings(sim.connection_urls[0]))
    scale = "real time" if speed == 1 else f"{speed:g}x"
    return [
        _row(f"MAVSDK {name} [{scale}]", f"{value:.2f}", "s wall")
        for name, value in timings.items()
    ]


def recogniser_accuracy(quick: bool = False) -> list[dict]:
    """The recogniser on flown vs synthetic libraries (issue 2's pipeline, unchanged)."""
    from sklearn.model_selection import RepeatedStratifiedKFold, cross_val_score

    from recogniser.pipeline import RecogniserConfig, make_classifier, prepare_flights
    from recogniser.synthetic_flights import synthetic_behaviours
    from sim.record import record_behaviours

    started = time.perf_counter()
    flown = record_behaviours(40, seed=0)
    record_wall = time.perf_counter() - started
    synthetic = synthetic_behaviours(100, random_state=0)
    config = RecogniserConfig()
    Xf, yf = prepare_flights(flown, config), np.array([t.label for t in flown])
    Xs, ys = prepare_flights(synthetic, config), np.array([t.label for t in synthetic])
    cv = RepeatedStratifiedKFold(n_splits=5, n_repeats=2 if quick else 10, random_state=0)
    rows = [_row("sim record, 40 per behaviour (200 flights), wall", f"{record_wall:.1f}", "s")]
    for name, X, y in (("flown", Xf, yf), ("synthetic", Xs, ys)):
        scores = cross_val_score(make_classifier(config), X, y, cv=cv) * 100
        rows.append(
            _row(
                f"recogniser 5-fold CV accuracy on the {name} library",
                f"{scores.mean():.1f} +- {scores.std():.1f}",
                "%",
            )
        )
    cross = make_classifier(config).fit(Xs, ys).score(Xf, yf) * 100
    rows.append(_row("trained on synthetic, tested on flown", f"{cross:.1f}", "%"))
    back = make_classifier(config).fit(Xf, yf).score(Xs, ys) * 100
    rows.append(_row("trained on flown, tested on synthetic", f"{back:.1f}", "%"))
    both = cross_val_score(
        make_classifier(config), np.vstack([Xs, Xf]), np.concatenate([ys, yf]), cv=cv
    )
    rows.append(_row("5-fold CV on synthetic + flown together", f"{both.mean() * 100:.1f}", "%"))
    return rows


def measure(quick: bool = False) -> list[dict]:
    rows = sim_speed(30.0 if quick else 120.0)
    rows += hover_error(20.0 if quick else 60.0)
    rows += mavsdk_actions(4.0 if quick else 1.0)
    try:
        rows += recogniser_accuracy(quick)
    except ImportError as error:  # the recogniser pipeline is another issue's work
        rows.append(_row("recogniser accuracy", f"not available: {error}", ""))
    return rows


if __name__ == "__main__":
    from bench import script

    raise SystemExit(script(measure, __doc__))
