"""The mime strokes of the people generator, one drawing function per behaviour.

Independent of :mod:`tracker.scripted_mime` (no shared strokes or timing) and far wider.
Each function draws one stroke for a body and a miming side and returns the hand's path in
the body frame (:mod:`evaluation.body`; origin at the hips, ``x`` the person's left, ``y``
up, ``z`` forward) on the :data:`~evaluation.motion.DT` grid, with the parameters it drew.

Ranges (``s`` = height / 1.75 m; amplitudes are capped at ``0.6 s`` m for smaller people,
never below 0.1 m)
* every stroke: 0.6-3.0 s (hover 1.0-3.0 s: shorter is a pause, not a hover); amplitude
  0.10-0.60 m; a speed profile between constant speed and minimum jerk on a time warp
  (:func:`~evaluation.motion.progress`); a centre from the body midline to beyond the
  shoulder, 0-0.35 s m above the torso, 35-65 % of the arm's reach in front.
* ``take_off`` / ``land``: a rise / sink of the amplitude, drifting sideways or forwards by up
  to 35 % of it (slight diagonals), with a wobble of up to 1.5 cm.
* ``hover``: the hand held with tremor (1-4 mm at 5-11 Hz) and a slow drift of up to 4 cm.
* ``summon``: "come here". Either one pull (60 %) from 45-85 % of the reach in front towards
  the body, ending in front of the torso plane (8-20 cm), beside it (-5 to 8 cm, the hand
  beside the body) or behind it (5-25 cm behind, the hand passing the body's side), rising or
  dropping up to 10 cm on the way; or a beckoning (40 %): 2-4 pulls of 8-25 cm, 0.4-0.9 s
  each, the hand curling up to 5 cm on each pull, ending with a pull.
* ``circle``: 0.8-2.2 turns in a plane that is flat (35 %), frontal/upright (35 %), sagittal
  (10 %) or tilted 20-60 degrees from flat or frontal (20 %); either sense; radius 5-30 cm
  (diameter = the amplitude), ellipse aspect 0.75-1, the radius wandering +-10 %; at least
  0.45 s a turn.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from recogniser.types import CIRCLE, HOVER, LAND, SUMMON, TAKE_OFF

from .body import SIDES, Body
from .motion import DT, horizontal_direction, progress, samples, smoothstep, tremor, unit

STROKE_SECONDS = (0.6, 3.0)
HOVER_SECONDS = (1.0, 3.0)
AMPLITUDE = (0.10, 0.60)
CIRCLE_TURNS = (0.8, 2.2)
PLANES = ("flat", "frontal", "sagittal", "tilted")
SUMMON_ENDS = ("front", "beside", "behind")


@dataclass(frozen=True)
class StrokeRanges:
    """The size and place ranges strokes are drawn from (the defaults are the evaluation's:
    the module docstring). :data:`WIDE` is a wider variant that the learnt rejection is also
    fitted on (never the evaluation): the real tuning circles were drawn bigger, higher and
    further out than these defaults (``python -m evaluation.real_mimes``)."""

    amplitude: tuple[float, float] = AMPLITUDE
    height: tuple[float, float] = (0.0, 0.35)
    """The centre's height above the torso joint, in metres for a 1.75 m adult."""
    reach: tuple[float, float] = (0.35, 0.65)
    """The centre's distance in front, as a fraction of the arm's reach."""


DEFAULT_RANGES = StrokeRanges()
WIDE = StrokeRanges(amplitude=(0.10, 0.90), height=(0.0, 0.60), reach=(0.35, 0.85))


@dataclass(frozen=True)
class Stroke:
    """One drawn stroke: the hand's path ``(n, 3)`` in the body frame and how it was drawn."""

    behaviour: str
    path: np.ndarray
    detail: dict[str, Any] = field(default_factory=dict)

    @property
    def seconds(self) -> float:
        return (len(self.path) - 1) * DT


def amplitude(body: Body, rng: np.random.Generator, ranges: StrokeRanges = DEFAULT_RANGES) -> float:
    """A stroke's size: 0.1-0.6 m, the top scaled down for people under 1.75 m."""
    low, high = ranges.amplitude
    return float(rng.uniform(low, max(low, high * min(1.0, body.scale))))


def centre(
    body: Body, side: str, rng: np.random.Generator, ranges: StrokeRanges = DEFAULT_RANGES
) -> np.ndarray:
    """Where a stroke happens: in front of the chest, on the miming hand's side."""
    return np.array(
        [
            SIDES[side] * rng.uniform(0.0, 1.3) * body.shoulder_half,
            body.torso_rise + rng.uniform(*ranges.height) * body.scale,
            rng.uniform(*ranges.reach) * body.reach,
        ]
    )


def _duration(rng: np.random.Generator, low: float = STROKE_SECONDS[0]) -> float:
    return float(rng.uniform(low, STROKE_SECONDS[1]))


def _vertical(
    body: Body, side: str, rng: np.random.Generator, sign: float, ranges: StrokeRanges
) -> Stroke:
    """A rise (``sign`` +1, take-off) or a sink (-1, land)."""
    size = amplitude(body, rng, ranges)
    seconds = _duration(rng)
    n = samples(seconds)
    start = centre(body, side, rng, ranges)
    if sign > 0:
        start[1] = body.torso_rise + rng.uniform(-0.10, 0.20) * body.scale
    else:
        start[1] = max(
            body.torso_rise + rng.uniform(0.25, 0.55) * body.scale,
            body.torso_rise - 0.10 * body.scale + size,
        )
    drift = horizontal_direction(rng) * rng.uniform(0.0, 0.35) * size
    travel = np.array([0.0, sign * size, 0.0]) + drift
    s = progress(n, rng)[:, None]
    wobble_dir = unit(np.cross(travel, rng.normal(size=3)))
    wobble = np.sin(np.pi * rng.uniform(1.0, 3.0) * s) * wobble_dir * rng.uniform(0.0, 0.015)
    path = start + s * travel + wobble
    behaviour = TAKE_OFF if sign > 0 else LAND
    return Stroke(
        behaviour,
        path,
        {"amplitude": size, "seconds": seconds, "drift": float(np.linalg.norm(drift))},
    )


def take_off(
    body: Body, side: str, rng: np.random.Generator, ranges: StrokeRanges = DEFAULT_RANGES
) -> Stroke:
    return _vertical(body, side, rng, +1.0, ranges)


def land(
    body: Body, side: str, rng: np.random.Generator, ranges: StrokeRanges = DEFAULT_RANGES
) -> Stroke:
    return _vertical(body, side, rng, -1.0, ranges)


def hover(
    body: Body, side: str, rng: np.random.Generator, ranges: StrokeRanges = DEFAULT_RANGES
) -> Stroke:
    seconds = float(rng.uniform(*HOVER_SECONDS))
    n = samples(seconds)
    drift = unit(rng.normal(size=3)) * rng.uniform(0.0, 0.04)
    s = smoothstep(np.linspace(0.0, 1.0, n))[:, None]
    shake = rng.uniform(0.001, 0.004)
    path = centre(body, side, rng, ranges) + s * drift + tremor(n, shake, rng)
    return Stroke(
        HOVER,
        path,
        {"seconds": seconds, "drift": float(np.linalg.norm(drift)), "tremor": shake},
    )


def summon(
    body: Body, side: str, rng: np.random.Generator, ranges: StrokeRanges = DEFAULT_RANGES
) -> Stroke:
    if rng.random() < 0.6:
        return _pull(body, side, rng, ranges)
    return _beckon(body, side, rng, ranges)


def _pull(body: Body, side: str, rng: np.random.Generator, ranges: StrokeRanges) -> Stroke:
    """One pull towards the body, ending in front of, beside or behind the torso plane."""
    end_kind = str(rng.choice(SUMMON_ENDS))
    size = amplitude(body, rng, ranges)
    start = centre(body, side, rng, ranges)
    end = start.copy()
    outside = SIDES[side] * (body.shoulder_half + rng.uniform(0.05, 0.20) * body.scale)
    if end_kind == "front":
        end[2] = rng.uniform(0.08, 0.20)
    elif end_kind == "beside":
        end[0], end[2] = outside, rng.uniform(-0.05, 0.08)
    else:
        end[0], end[2] = outside, -rng.uniform(0.05, 0.25)
    start[2] = min(end[2] + size, 0.85 * body.reach)
    end[1] = start[1] + rng.uniform(-0.10, 0.10)
    seconds = _duration(rng)
    n = samples(seconds)
    s = progress(n, rng)
    # The hand swings out to the side late in the pull, as it passes the body.
    sideways = smoothstep(s**1.5)
    path = np.column_stack(
        [
            start[0] + sideways * (end[0] - start[0]),
            start[1] + s * (end[1] - start[1]),
            start[2] + s * (end[2] - start[2]),
        ]
    )
    return Stroke(
        SUMMON,
        path,
        {
            "style": "pull",
            "end": end_kind,
            "end_forward": float(end[2]),
            "amplitude": float(start[2] - end[2]),
            "seconds": seconds,
        },
    )


def _beckon(body: Body, side: str, rng: np.random.Generator, ranges: StrokeRanges) -> Stroke:
    """Repeated pulls (the beckoning "come here"), ending with a pull."""
    pulls = int(rng.integers(2, 5))
    period = float(rng.uniform(0.4, 0.9))
    seconds = float(np.clip((pulls - 0.5) * period, STROKE_SECONDS[0], STROKE_SECONDS[1]))
    n = samples(seconds)
    t = np.linspace(0.0, seconds, n)
    far = centre(body, side, rng, ranges)
    far[2] = rng.uniform(0.35, 0.60) * body.reach
    depth = rng.uniform(0.08, 0.25) * min(1.0, body.scale)
    curl = rng.uniform(0.0, 0.05)
    # 0 at the far point, 1 at the near point; ends near after the last pull.
    pulled = 0.5 * (1.0 - np.cos(2 * np.pi * t / period))
    pulled[t > (pulls - 0.5) * period] = 1.0
    path = np.column_stack([np.full(n, far[0]), far[1] + curl * pulled, far[2] - depth * pulled])
    return Stroke(
        SUMMON,
        path,
        {
            "style": "beckon",
            "pulls": pulls,
            "end": "front",
            "end_forward": float(far[2] - depth),
            "amplitude": float(depth),
            "seconds": seconds,
        },
    )


def _plane(kind: str, rng: np.random.Generator) -> np.ndarray:
    """The unit normal of a circle's plane in the body frame."""
    if kind == "flat":
        return np.array([0.0, 1.0, 0.0])
    if kind == "frontal":
        return np.array([0.0, 0.0, 1.0])
    if kind == "sagittal":
        return np.array([1.0, 0.0, 0.0])
    base = np.array([0.0, 1.0, 0.0]) if rng.random() < 0.5 else np.array([0.0, 0.0, 1.0])
    axis = unit(np.cross(base, horizontal_direction(rng) + rng.normal(0, 0.3, 3)))
    tilt = np.radians(rng.uniform(20.0, 60.0))
    # Rodrigues: rotate the base normal about ``axis`` by ``tilt``.
    return unit(
        base * np.cos(tilt)
        + np.cross(axis, base) * np.sin(tilt)
        + axis * (axis @ base) * (1 - np.cos(tilt))
    )


def circle(
    body: Body, side: str, rng: np.random.Generator, ranges: StrokeRanges = DEFAULT_RANGES
) -> Stroke:
    kind = str(rng.choice(PLANES, p=[0.35, 0.35, 0.10, 0.20]))
    normal = _plane(kind, rng)
    turns = float(rng.uniform(*CIRCLE_TURNS))
    sense = float(rng.choice([-1.0, 1.0]))
    seconds = float(rng.uniform(max(STROKE_SECONDS[0], 0.45 * turns), STROKE_SECONDS[1]))
    radius = amplitude(body, rng, ranges) / 2.0
    aspect = rng.uniform(0.75, 1.0)
    n = samples(seconds)
    # An orthonormal basis (first, second) of the plane with first x second = normal, so a
    # positive angle turns counter-clockwise seen from the side the normal points to.
    first = unit(np.cross(normal, rng.normal(size=3)))
    second = np.cross(normal, first)
    angle = rng.uniform(0, 2 * np.pi) + sense * 2 * np.pi * turns * progress(n, rng)
    wander = 1.0 + 0.1 * np.sin(2 * np.pi * rng.uniform(0.2, 1.0) * np.linspace(0, 1, n))
    r = radius * wander[:, None]
    middle = centre(body, side, rng, ranges)
    path = middle + r * (np.cos(angle)[:, None] * first + aspect * np.sin(angle)[:, None] * second)
    return Stroke(
        CIRCLE,
        path,
        {
            "plane": kind,
            "normal": tuple(float(v) for v in normal),
            "centre": tuple(float(v) for v in middle),
            "turns": turns,
            "sense": sense,
            "radius": float(radius),
            "seconds": seconds,
        },
    )


DRAW: dict[str, Callable[..., Stroke]] = {
    TAKE_OFF: take_off,
    LAND: land,
    HOVER: hover,
    SUMMON: summon,
    CIRCLE: circle,
}
"""Behaviour -> its stroke-drawing function."""
