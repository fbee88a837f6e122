"""Speed profiles: how far along its path a hand is at each moment of a movement.

A profile maps normalised time ``s`` in ``[0, 1]`` to progress ``p(s)`` in ``[0, 1]``, with
``p(0) = 0``, ``p(1) = 1``, monotone, and zero speed at both ends (a reaching hand starts and
stops at rest). Three families, because people differ in how they move:

* ``minimum_jerk``: ``p = 10 s^3 - 15 s^4 + 6 s^5`` (Flash and Hogan 1985), the symmetric
  bell-shaped speed of an unhurried point-to-point reach.
* ``skewed``: the minimum-jerk bell with its speed peak moved to ``peak`` in
  ``[0.3, 0.7]`` of the movement (a quick start and a slow approach, or the reverse), by the
  time warp ``s -> s^a`` with ``a = log 0.5 / log peak``.
* ``plateau``: speed ramps smoothly up over the first ``ramp`` of the time (``[0.1, 0.3]``),
  stays level, and ramps down over the last ``ramp``: a steady, deliberate stroke, the way
  people draw circles and shapes.

:func:`draw_profile` picks one at random; :func:`stepped` turns any profile into two steps
with a pause between (a hand lifted in two pushes).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

Profile = Callable[[np.ndarray], np.ndarray]


def minimum_jerk(s: np.ndarray) -> np.ndarray:
    """Minimum-jerk progress: 10 s^3 - 15 s^4 + 6 s^5."""
    s = np.clip(np.asarray(s, dtype=float), 0.0, 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s**2)


def skewed(peak: float) -> Profile:
    """Minimum jerk with its speed peak at ``peak`` (0.5 is plain minimum jerk)."""
    exponent = np.log(0.5) / np.log(peak)

    def progress(s: np.ndarray) -> np.ndarray:
        return minimum_jerk(np.clip(np.asarray(s, dtype=float), 0.0, 1.0) ** exponent)

    return progress


def plateau(ramp: float) -> Profile:
    """Speed rising smoothly over ``ramp`` of the time, level, falling over the last ``ramp``."""
    grid = np.linspace(0.0, 1.0, 2001)
    up = np.clip(grid / ramp, 0.0, 1.0)
    down = np.clip((1.0 - grid) / ramp, 0.0, 1.0)
    speed = minimum_jerk(np.minimum(up, down))  # a smoothstep ramp at each end
    distance = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]))])
    distance /= distance[-1]

    def progress(s: np.ndarray) -> np.ndarray:
        return np.interp(np.asarray(s, dtype=float), grid, distance)

    return progress


@dataclass(frozen=True)
class DrawnProfile:
    """A profile with the name and parameter it was drawn with (for the ground truth)."""

    name: str
    parameter: float
    progress: Profile


def draw_profile(rng: np.random.Generator, steady: bool = False) -> DrawnProfile:
    """One speed profile: minimum jerk, skewed (peak 0.3-0.7) or plateau (ramp 0.1-0.3).

    ``steady`` favours the plateau (drawing circles and shapes): 60 % plateau, 20 % each of
    the others; otherwise 40 % minimum jerk, 40 % skewed, 20 % plateau.
    """
    weights = [0.2, 0.2, 0.6] if steady else [0.4, 0.4, 0.2]
    kind = ("minimum_jerk", "skewed", "plateau")[int(rng.choice(3, p=weights))]
    if kind == "skewed":
        peak = float(rng.uniform(0.3, 0.7))
        return DrawnProfile(kind, peak, skewed(peak))
    if kind == "plateau":
        ramp = float(rng.uniform(0.1, 0.3))
        return DrawnProfile(kind, ramp, plateau(ramp))
    return DrawnProfile(kind, 0.5, minimum_jerk)


def stepped(profile: Profile, first_share: float, pause: float) -> Profile:
    """Two movements with a stop between: ``first_share`` of the distance, a pause of
    ``pause`` of the time, then the rest; each movement follows ``profile``."""
    move = (1.0 - pause) / 2.0

    def progress(s: np.ndarray) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        first = first_share * profile(np.clip(s / move, 0.0, 1.0))
        second = (1.0 - first_share) * profile(np.clip((s - move - pause) / move, 0.0, 1.0))
        return first + second

    return progress
