"""Behaviour recordings flown by the simulated vehicle itself: the flown behaviour library.

Each recording is one behaviour flown in-process (no UDP) by a fresh, seeded
:class:`~sim.vehicle.SimulatedVehicle` through its own autopilot modes and controller:

==========  ==================================================================================
take_off    on the ground, arm, TAKEOFF to 1-6 m at a climb speed of 0.6-2.5 m/s, into HOLD
land        hovering at 1-6 m, LAND at 0.4-1.2 m/s (faster above 2-6 m), until touchdown
hover       HOLD at 1-6 m for 3-9 s in 0-4 m/s of gusty wind with estimator drift
summon      from 3-12 m away in any direction, goto (DO_REPOSITION) at 1-4 m/s to a safe
            1-2.5 m from the user, rising or sinking up to 0.5 m
circle      ORBIT of radius 1-3.5 m at 0.8-3 m/s, either direction, 0.7-1.3 turns
==========  ==================================================================================

The user stands at the origin; the vehicle starts up to 6 m away (summon: further).
Every flight also draws its own wind, gusts and estimator noise. Positions are the
vehicle's *true* position (what a camera watching it would see), sampled at ``rate`` Hz,
converted from local NED to the canonical frame (:func:`recogniser.joints.ned_to_canonical`),
as a :class:`~recogniser.track.JointTrack` of the joint ``"vehicle"`` with times from the
behaviour's start, ``label`` the behaviour, ``subject`` ``"sim-<seed>"``, ``source="sim"``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from recogniser.joints import VEHICLE, ned_to_canonical
from recogniser.track import JointTrack

from .px4_types import AutopilotConfig, FlightMode
from .sensors import NoiseParams
from .vehicle import SimulatedVehicle, VehicleConfig

BEHAVIOURS: tuple[str, ...] = ("take_off", "land", "hover", "summon", "circle")


@dataclass(frozen=True)
class RecordSettings:
    """Settings of :func:`main` (``pantomime sim record``)."""

    out: Path = Path("behaviours-sim")
    per_behaviour: int = 40
    seed: int = 0
    rate: float = 20.0
    """Samples per second (the synthetic generator's default)."""
    behaviours: tuple[str, ...] = BEHAVIOURS
    overwrite: bool = False

    def __post_init__(self) -> None:
        unknown = set(self.behaviours) - set(BEHAVIOURS)
        if unknown:
            raise ValueError(f"unknown behaviour(s) {sorted(unknown)}; known: {BEHAVIOURS}")
        if self.per_behaviour < 1:
            raise ValueError(f"per_behaviour must be at least 1, got {self.per_behaviour}")
        if not 1.0 <= self.rate <= 250.0:
            raise ValueError(f"rate must be 1..250 Hz, got {self.rate}")


class _Flight:
    """One vehicle flying one behaviour, sampling its true position at a fixed rate."""

    def __init__(self, rng: np.random.Generator, rate: float, autopilot: dict | None = None):
        self.rng = rng
        wind_speed = rng.uniform(0.0, 2.5)
        wind_dir = rng.uniform(0.0, 2 * math.pi)
        noise_scale = rng.uniform(0.2, 1.0)
        config = VehicleConfig(
            noise=True,
            noise_params=replace(
                NoiseParams(),
                drift_std_xy=0.25 * noise_scale,
                drift_std_z=0.08 * noise_scale,
            ),
            wind=(wind_speed * math.cos(wind_dir), wind_speed * math.sin(wind_dir)),
            wind_gust=rng.uniform(0.0, 0.6),
            seed=int(rng.integers(2**31)),
            autopilot=AutopilotConfig(estimator_ready_s=0.0, **(autopilot or {})),
        )
        self.seed = config.seed
        self.vehicle = SimulatedVehicle(config)
        self.period = 1.0 / rate
        # Where the vehicle's local origin (its start on the ground) is, seen from the user.
        angle = rng.uniform(0.0, 2 * math.pi)
        radius = rng.uniform(0.0, 6.0)
        self.origin = (radius * math.cos(angle), radius * math.sin(angle))
        self.times: list[float] = []
        self.positions: list[tuple[float, float, float]] = []
        self._start: float | None = None
        self._next = 0.0

    def start_recording(self) -> None:
        self._start = self.vehicle.time
        self._next = self._start
        self._sample()

    def _sample(self) -> None:
        v = self.vehicle
        p = v.state.position
        assert self._start is not None  # _sample runs only after start()
        self.times.append(v.time - self._start)
        self.positions.append((p[0] + self.origin[0], p[1] + self.origin[1], p[2]))
        self._next += self.period

    def fly(self, seconds: float) -> None:
        self.until(lambda: False, seconds)

    def until(self, done: Callable[[], bool], timeout: float) -> None:
        """Step until ``done()`` (checked at the control rate) or ``timeout`` seconds."""
        v = self.vehicle
        end = v.time + timeout
        while v.time < end:
            v.step()
            if self._start is not None and v.time + 1e-9 >= self._next:
                self._sample()
            if v._steps % 5 == 0 and done():
                return

    def track(self, label: str) -> JointTrack:
        ned = np.asarray(self.positions, dtype=float)
        return JointTrack(
            np.asarray(self.times, dtype=float),
            ned_to_canonical(ned)[:, None, :],
            (VEHICLE,),
            label=label,
            subject=f"sim-{self.seed}",
            source="sim",
        )

    # helpers
    def stopped(self, tolerance: float = 0.1) -> bool:
        v = self.vehicle.state.velocity
        return math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2) < tolerance

    def settle_in_air(self, north: float, east: float, height: float) -> None:
        self.vehicle.place_in_air(north, east, height, yaw=self.rng.uniform(-math.pi, math.pi))
        self.fly(1.0)  # let the integrators take up wind and drift before recording


def _take_off(rng: np.random.Generator, rate: float) -> JointTrack:
    height = rng.uniform(1.0, 6.0)
    flight = _Flight(rng, rate, {"takeoff_speed": rng.uniform(0.6, 2.5)})
    ap = flight.vehicle.autopilot
    flight.fly(0.05)
    ap.arm()
    flight.start_recording()
    flight.fly(rng.uniform(0.0, 1.0))  # motors idling before the climb
    ap.takeoff(height)
    flight.until(lambda: ap.mode is FlightMode.HOLD, 30.0)
    flight.fly(rng.uniform(0.3, 1.5))
    return flight.track("take_off")


def _land(rng: np.random.Generator, rate: float) -> JointTrack:
    flight = _Flight(
        rng,
        rate,
        {
            "land_speed": rng.uniform(0.4, 1.2),
            "land_slow_altitude": rng.uniform(2.0, 6.0),
            "descent_speed": rng.uniform(1.0, 2.0),
        },
    )
    ap = flight.vehicle.autopilot
    flight.settle_in_air(0.0, 0.0, rng.uniform(1.0, 6.0))
    flight.start_recording()
    flight.fly(rng.uniform(0.0, 0.8))
    ap.land()
    flight.until(lambda: ap.landed, 30.0)
    flight.fly(rng.uniform(0.3, 1.0))
    return flight.track("land")


def _hover(rng: np.random.Generator, rate: float) -> JointTrack:
    flight = _Flight(rng, rate)
    # Hover is about drift: more wind and gusts than the other behaviours.
    wind = flight.vehicle.quad.wind
    speed, direction = rng.uniform(0.0, 4.0), rng.uniform(0.0, 2 * math.pi)
    wind.mean = (speed * math.cos(direction), speed * math.sin(direction), 0.0)
    wind.gust_std = rng.uniform(0.2, 1.2)
    flight.settle_in_air(0.0, 0.0, rng.uniform(1.0, 6.0))
    flight.start_recording()
    flight.fly(rng.uniform(3.0, 9.0))
    return flight.track("hover")


def _summon(rng: np.random.Generator, rate: float) -> JointTrack:
    flight = _Flight(rng, rate)
    ap = flight.vehicle.autopilot
    height = rng.uniform(1.0, 6.0)
    # The user is at the origin of the recording frame: start far out along a bearing.
    bearing = rng.uniform(0.0, 2 * math.pi)
    distance = rng.uniform(3.0, 12.0)
    safe = rng.uniform(1.0, 2.5)
    un, ue = math.cos(bearing), math.sin(bearing)
    on, oe = flight.origin
    start = (distance * un - on, distance * ue - oe)  # in the vehicle's local frame
    stop = (safe * un - on, safe * ue - oe)
    flight.settle_in_air(start[0], start[1], height)
    flight.start_recording()
    flight.fly(rng.uniform(0.0, 0.8))
    climb = rng.uniform(-0.5, 0.5)
    ap.reposition(stop[0], stop[1], -(height + climb), speed=rng.uniform(1.0, 4.0))

    def arrived() -> bool:  # as the autopilot sees it: the truth is off by the drift
        p = flight.vehicle.estimate.position
        return math.hypot(p[0] - stop[0], p[1] - stop[1]) < 0.15 and flight.stopped(0.15)

    flight.until(arrived, 20.0)
    flight.fly(rng.uniform(0.2, 1.0))
    return flight.track("summon")


def _circle(rng: np.random.Generator, rate: float) -> JointTrack:
    flight = _Flight(rng, rate)
    ap = flight.vehicle.autopilot
    flight.settle_in_air(0.0, 0.0, rng.uniform(1.0, 6.0))
    radius = rng.uniform(1.0, 3.5)
    speed = min(rng.uniform(0.8, 3.0), math.sqrt(2.0 * radius))
    direction = rng.choice([-1.0, 1.0])
    # Centre one radius away, so the vehicle starts on its circle.
    angle = rng.uniform(0.0, 2 * math.pi)
    p = flight.vehicle.state.position
    centre = (p[0] + radius * math.cos(angle), p[1] + radius * math.sin(angle))
    behaviour = int(rng.choice([0, 1, 3]))
    flight.start_recording()
    ap.orbit(direction * radius, speed, behaviour, centre)
    turns = rng.uniform(0.7, 1.3)
    flight.fly(min(12.0, max(3.0, turns * 2 * math.pi * radius / speed)))
    return flight.track("circle")


_RECORDERS: dict[str, Callable[[np.random.Generator, float], JointTrack]] = {
    "take_off": _take_off,
    "land": _land,
    "hover": _hover,
    "summon": _summon,
    "circle": _circle,
}


def record_behaviours(
    per_behaviour: int = 40,
    seed: int | np.random.Generator = 0,
    rate: float = 20.0,
    behaviours: Sequence[str] = BEHAVIOURS,
) -> list[JointTrack]:
    """Fly each behaviour ``per_behaviour`` times in the simulator; return the tracks.

    Parameters
    ----------
    per_behaviour : int
    seed : int or numpy.random.Generator
        The same seed gives the same library, bit for bit.
    rate : float
        Samples per second.
    behaviours : sequence of str
        A subset of :data:`BEHAVIOURS`.

    Returns
    -------
    list of JointTrack
        Grouped by behaviour, in the order of ``behaviours``.
    """
    rng = np.random.default_rng(seed)
    tracks: list[JointTrack] = []
    for behaviour in behaviours:
        record = _RECORDERS[behaviour]
        streams = rng.spawn(per_behaviour)
        tracks.extend(record(stream, rate) for stream in streams)
    return tracks


def main(settings: RecordSettings) -> int:
    """Record the flown behaviour library into ``settings.out``."""
    from contract.recording import save_recordings  # the project's recording format

    started = time.perf_counter()
    tracks = record_behaviours(
        settings.per_behaviour, settings.seed, settings.rate, settings.behaviours
    )
    flown = sum(t.duration for t in tracks)
    meta = {
        "generator": "sim.record",
        "seed": settings.seed,
        "per_behaviour": settings.per_behaviour,
        "rate_hz": settings.rate,
        "behaviours": list(settings.behaviours),
        "frame": "canonical (user at the origin), true vehicle position",
    }
    folder = save_recordings(settings.out, tracks, meta, overwrite=settings.overwrite)
    wall = time.perf_counter() - started
    print(
        f"recorded {len(tracks)} flights ({flown:.0f} s flown) into {folder} in {wall:.1f} s wall",
        flush=True,
    )
    return 0
