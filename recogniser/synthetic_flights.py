"""A synthetic flight generator: quadrotor behaviours like the seed's in-house set (seed 2.1).

The seed's set has five classes (take-off, land, hover, summon, circle) of 3D flight
trajectories where "behaviours from the same class may appear radically different". Until
flown recordings from :mod:`sim` are used instead, this module generates such a library:
every trajectory draws its own height, speed, radius, direction, start point, duration,
idle margins and noise from the ranges in :class:`BehaviourRanges`.

Trajectories are in the canonical frame (:mod:`recogniser.joints`: y up, metres), as one
pseudo-joint ``"vehicle"``, sampled at ``rate`` Hz, with the user standing at the origin.
A behaviour library is just a list of labelled tracks: adding a behaviour is adding tracks
with a new label, no code.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .joints import VEHICLE
from .track import JointTrack
from .types import BEHAVIOURS, CIRCLE, HOVER, LAND, SUMMON, TAKE_OFF


@dataclass(frozen=True)
class BehaviourRanges:
    """Uniform ranges ``(low, high)`` that the generator draws each trajectory's parameters from.

    Units are metres, seconds and metres per second.
    """

    duration: tuple[float, float] = (3.0, 9.0)
    start_radius: tuple[float, float] = (0.0, 6.0)  # horizontal distance of the start point
    height: tuple[float, float] = (1.0, 6.0)  # take-off target, landing start, cruise height
    idle_fraction: tuple[float, float] = (0.0, 0.2)  # still time before and after the motion
    hover_drift: tuple[float, float] = (0.03, 0.3)  # std of the hover's wander
    summon_distance: tuple[float, float] = (2.0, 10.0)
    summon_stop: tuple[float, float] = (1.0, 2.5)  # safe distance from the user
    summon_climb: tuple[float, float] = (-0.5, 0.5)  # height change on the way
    circle_radius: tuple[float, float] = (0.5, 3.0)
    circle_turns: tuple[float, float] = (0.7, 1.3)
    lateral_drift: tuple[float, float] = (0.0, 0.3)  # sideways wander while climbing/sinking
    noise: tuple[float, float] = (0.005, 0.04)  # position measurement noise std


def _uniform(rng: np.random.Generator, bounds: tuple[float, float]) -> float:
    return float(rng.uniform(*bounds))


def _smoothstep(s: np.ndarray) -> np.ndarray:
    """Minimum-jerk progress 0 -> 1 (zero velocity and acceleration at both ends)."""
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10 - 15 * s + 6 * s**2)


def _progress(t: np.ndarray, duration: float, rng: np.random.Generator, ranges) -> np.ndarray:
    """Motion progress over time with random idle margins before and after the motion."""
    before = _uniform(rng, ranges.idle_fraction) * duration
    after = _uniform(rng, ranges.idle_fraction) * duration
    return _smoothstep((t - before) / max(duration - before - after, 1e-3))


def _wander(n: int, std: float, rng: np.random.Generator, smooth: int = 15) -> np.ndarray:
    """Smooth random wander ``(n, 3)`` with the given std (a filtered random walk)."""
    if std == 0.0:
        return np.zeros((n, 3))
    steps = rng.normal(size=(n + smooth, 3))
    kernel = np.hanning(smooth + 2)[1:-1]
    walk = np.stack([np.convolve(steps[:, k], kernel, mode="valid")[:n] for k in range(3)], axis=1)
    walk -= walk.mean(axis=0)
    scale = walk.std(axis=0).max()
    return walk * (std / scale) if scale > 0 else walk


def _horizontal(rng: np.random.Generator, radius: float) -> np.ndarray:
    angle = rng.uniform(0.0, 2 * np.pi)
    return radius * np.array([np.cos(angle), 0.0, np.sin(angle)])


def _up(height: float) -> np.ndarray:
    return np.array([0.0, height, 0.0])


def _take_off(t, d, rng, r):
    start = _horizontal(rng, _uniform(rng, r.start_radius))
    climb = _progress(t, d, rng, r) * _uniform(rng, r.height)
    path = start + climb[:, None] * np.array([0.0, 1.0, 0.0])
    return path + _wander(len(t), _uniform(rng, r.lateral_drift), rng) * [1, 0, 1]


def _land(t, d, rng, r):
    height = _uniform(rng, r.height)
    start = _horizontal(rng, _uniform(rng, r.start_radius)) + _up(height)
    sink = _progress(t, d, rng, r) * height
    path = start - sink[:, None] * np.array([0.0, 1.0, 0.0])
    return path + _wander(len(t), _uniform(rng, r.lateral_drift), rng) * [1, 0, 1]


def _hover(t, d, rng, r):
    centre = _horizontal(rng, _uniform(rng, r.start_radius)) + _up(_uniform(rng, r.height))
    return centre + _wander(len(t), _uniform(rng, r.hover_drift), rng)


def _summon(t, d, rng, r):
    direction = _horizontal(rng, 1.0)
    height = _uniform(rng, r.height)
    start = direction * _uniform(rng, r.summon_distance) + _up(height)
    stop = direction * _uniform(rng, r.summon_stop) + _up(height + _uniform(rng, r.summon_climb))
    s = _progress(t, d, rng, r)[:, None]
    return start + s * (stop - start) + _wander(len(t), 0.3 * _uniform(rng, r.lateral_drift), rng)


def _circle(t, d, rng, r):
    centre = _horizontal(rng, _uniform(rng, r.start_radius)) + _up(_uniform(rng, r.height))
    radius = _uniform(rng, r.circle_radius)
    sense = rng.choice([-1.0, 1.0])
    phase = rng.uniform(0, 2 * np.pi) + sense * 2 * np.pi * _uniform(rng, r.circle_turns) * (t / d)
    ring = np.column_stack([np.cos(phase), np.zeros_like(phase), np.sin(phase)])
    return centre + radius * ring + _wander(len(t), 0.1 * radius, rng) * [0, 1, 0]


_GENERATORS: dict[str, Callable] = {
    TAKE_OFF: _take_off,
    LAND: _land,
    HOVER: _hover,
    SUMMON: _summon,
    CIRCLE: _circle,
}


def synthetic_behaviours(
    n_per_behaviour: int = 100,
    behaviours: tuple[str, ...] = BEHAVIOURS,
    rate: float = 20.0,
    ranges: BehaviourRanges | None = None,
    random_state: int | np.random.Generator | None = 0,
) -> list[JointTrack]:
    """Generate a labelled library of quadrotor flights.

    Parameters
    ----------
    n_per_behaviour : int
        Trajectories per behaviour.
    behaviours : tuple of str
        Which of :data:`BEHAVIOURS` to generate.
    rate : float
        Samples per second.
    ranges : BehaviourRanges, optional
        Parameter ranges; the defaults are documented on the class.
    random_state : int or Generator
        Seed; the same seed gives the same library.

    Returns
    -------
    list of JointTrack
        Tracks of the joint ``"vehicle"``, labelled, ``source="synthetic"``.
    """
    rng = np.random.default_rng(random_state)
    ranges = ranges or BehaviourRanges()
    tracks = []
    for behaviour in behaviours:
        generate = _GENERATORS[behaviour]
        for i in range(n_per_behaviour):
            duration = _uniform(rng, ranges.duration)
            t = np.arange(0.0, duration, 1.0 / rate)
            path = generate(t, duration, rng, ranges)
            path = path + rng.normal(scale=_uniform(rng, ranges.noise), size=path.shape)
            tracks.append(
                JointTrack(
                    t,
                    path[:, None, :],
                    (VEHICLE,),
                    label=behaviour,
                    subject=f"synthetic-{i}",
                    source="synthetic",
                )
            )
    return tracks
