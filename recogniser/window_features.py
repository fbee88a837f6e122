"""What a classified window shows besides its behaviour: the features the learnt rejection
(:mod:`recogniser.rejection`) reads to tell a mime from everyday motion.

The k-NN says which behaviour a window is most like; it cannot say that a wave, a scratch of
the head or a look at a watch is like none of them, because everything small looks like a
hover and everything straight like a take-off, land or summon. These features describe the
motion itself, in the body frame (:mod:`recogniser.body_frame`) and in arm lengths where a
size matters, so that a model learnt from real everyday motion can:

* **fit**: the leader's posterior, its margin over the second, and how far the window is
  from the nearest library flight of the leader (``log_novelty``, in typical library
  neighbour distances);
* **size and shape**: the extent; path length over extent (a line 1, a circle about 3, a
  wave or a tremor far more); net displacement over extent (a circle closes, a stroke does
  not); the rise and the approach (towards the body) over extent;
* **pace**: peak and mean speed over 0.1 s, direction reversals a second along the main
  axis and the share of velocity energy above 2 Hz (waves, scratching, beckoning);
* **where**: elevation, reach and outward position of the hand (mean, extremes), how high
  the other hand is, how close the hand comes to the head;
* **figure geometry**: turns about the centre once the plane is levelled, planarity and
  roundness of the spread, and how much of the path's turning happens at corners (a circle
  turns evenly; a tick, a triangle or a square turns at a few sharp corners).

Every feature is finite: logs are taken of values clipped away from zero.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

FEATURES: tuple[str, ...] = (
    "scale",
    "levelled_reading",
    "stroke_reading",
    "confidence",
    "margin",
    "log_novelty",
    "log_extent",
    "log_path_ratio",
    "net_ratio",
    "rise",
    "approach",
    "log_peak_speed",
    "log_mean_speed",
    "reversals",
    "high_frequency",
    "elevation_mean",
    "elevation_min",
    "elevation_max",
    "reach_mean",
    "reach_max",
    "outward_mean",
    "outward_abs_max",
    "other_elevation_max",
    "head_distance_min",
    "turns",
    "planarity",
    "roundness",
    "corner_share",
)
"""The feature names, in the order :func:`describe` returns them."""

SAMPLE_DT = 0.05
"""Seconds between the samples of the evenly resampled hand path the pace is measured on."""
SPEED_LAG = 2
"""Samples (0.1 s) over which speed is measured: short enough that a 3 Hz wave's swing is
seen (0.2 s is a whole half period of a 2.5 Hz wave, which then looks still)."""
_TINY = 1e-4


@dataclass(frozen=True)
class Pace:
    """Speeds (m/s, over 0.1 s) and oscillation of an evenly sampled path."""

    peak_speed: float
    mean_speed: float
    reversals: float
    high_frequency: float


def pace(path: np.ndarray, dt: float = SAMPLE_DT) -> Pace:
    """Speed and oscillation of a path ``(n, 3)`` sampled every ``dt`` seconds.

    Examples
    --------
    >>> t = np.arange(0, 2.0, 0.05)
    >>> wave = np.column_stack([0.08 * np.sin(2 * np.pi * 2.5 * t), 0 * t, 0 * t])
    >>> pace(wave).reversals  # two a period (5 a second), less the ends the smoothing trims
    4.5
    """
    n = len(path)
    lag = min(SPEED_LAG, n - 1)
    step = np.linalg.norm(path[lag:] - path[:-lag], axis=1) / (lag * dt)
    # Smoothed velocity (0.15 s moving average) along the main axis of motion.
    kernel = np.ones(3) / 3.0
    smooth = np.column_stack([np.convolve(path[:, k], kernel, mode="valid") for k in range(3)])
    velocity = np.diff(smooth, axis=0) / dt
    reversals = 0.0
    high = 0.0
    if len(velocity) >= 2:
        centred = smooth - smooth.mean(axis=0)
        axis = np.linalg.eigh(centred.T @ centred)[1][:, -1]
        along = velocity @ axis
        moving = np.abs(along) > 0.05  # m/s: slower is noise, not a change of direction
        signs = np.sign(along[moving])
        reversals = float(np.count_nonzero(np.diff(signs) != 0)) / (n * dt)
        spectrum = np.abs(np.fft.rfft(velocity - velocity.mean(axis=0), axis=0)) ** 2
        frequency = np.fft.rfftfreq(len(velocity), dt)
        total = spectrum.sum()
        high = float(spectrum[frequency > 2.0].sum() / total) if total > 0 else 0.0
    return Pace(float(step.max()), float(step.mean()), reversals, high)


CORNER_FRACTION = 0.2
"""The sharpest share of a path's samples whose turning :func:`corner_share` counts."""


def corner_share(path: np.ndarray, dt: float = SAMPLE_DT) -> float:
    """The share of a path's turning (radians of heading change, where it moves) done in its
    sharpest :data:`CORNER_FRACTION` of samples: about 0.2 for a circle, towards 1 for a
    path of straight strokes joined at a few corners (the three-sample smoothing spreads each
    corner over about three samples); 0 for a path that hardly turns or moves.

    Examples
    --------
    >>> s = np.linspace(0, 2 * np.pi, 41)
    >>> round(corner_share(0.2 * np.column_stack([np.cos(s), np.sin(s), 0 * s])), 2)
    0.19
    >>> a = np.linspace(0, 1, 15)
    >>> tick = np.concatenate([np.column_stack([0.1 * a, -0.1 * a, 0 * a]),
    ...                        np.column_stack([0.1 + 0.2 * a, 0.3 * a - 0.1, 0 * a])])
    >>> round(corner_share(tick), 2)
    1.0
    """
    points = np.asarray(path, float)
    if len(points) < 5:
        return 0.0
    kernel = np.ones(3) / 3.0
    smooth = np.column_stack([np.convolve(points[:, k], kernel, mode="valid") for k in range(3)])
    velocity = np.diff(smooth, axis=0) / dt
    speed = np.linalg.norm(velocity, axis=1)
    moving = speed > max(0.05, 0.2 * float(speed.max()))
    velocity, speed = velocity[moving], speed[moving]
    if len(velocity) < 3:
        return 0.0
    cosine = np.einsum("ij,ij->i", velocity[1:], velocity[:-1]) / (speed[1:] * speed[:-1])
    turning = np.arccos(np.clip(cosine, -1.0, 1.0))
    total = float(turning.sum())
    if total < 0.5:  # radians: a straight stroke's noise, not a figure
        return 0.0
    sharpest = max(1, round(CORNER_FRACTION * len(turning)))
    return float(np.sort(turning)[-sharpest:].sum() / total)


def describe(
    *,
    path: np.ndarray,
    arm: float,
    scale: float,
    hypothesis: int,
    posterior: np.ndarray,
    novelty: np.ndarray,
    leader: int,
    elevation: np.ndarray,
    reach: np.ndarray,
    outward: np.ndarray,
    other_elevation: np.ndarray,
    head_distance: np.ndarray,
    turns: float,
    spread: np.ndarray,
    motion: Pace,
) -> np.ndarray:
    """The :data:`FEATURES` of one window's candidate, as a float vector.

    Parameters
    ----------
    path : array (n, 3)
        The hand's body-frame path, evenly resampled (metres).
    arm : float
        Arm length (metres).
    scale : float
        The window's length (s).
    hypothesis : int
        How the path was read (:class:`recogniser.observe.Hypothesis`: 0 as it is, 1
        levelled into its plane, 2 the newest stroke).
    posterior, novelty : arrays (C,)
        Posterior over the library's behaviours, and the distance to each behaviour's
        nearest flight in typical library neighbour distances.
    leader : int
        Index of the leading behaviour.
    elevation, reach, outward : arrays (T,)
        The hand's frames (arm lengths, NaN where untracked).
    other_elevation, head_distance : arrays (T,)
        The other hand's elevation, the hand's distance from the head (arm lengths); NaN
        where unknown.
    turns : float
        Turns of the levelled path about its centre.
    spread : array (3,)
        Scatter eigenvalues of the path, ascending.
    motion : Pace
    """
    extent = float(np.ptp(path, axis=0).max())
    steps = np.linalg.norm(np.diff(path, axis=0), axis=1).sum()
    net = path[-1] - path[0]
    ranked = np.sort(posterior)[::-1]
    span = max(extent, _TINY)

    def extreme(values: np.ndarray, how, default: float) -> float:
        values = values[np.isfinite(values)]
        return float(how(values)) if values.size else default

    values = [
        scale,
        float(hypothesis == 1),
        float(hypothesis == 2),
        float(posterior[leader]),
        float(ranked[0] - ranked[1]) if len(ranked) > 1 else 1.0,
        float(np.log(max(float(novelty[leader]), _TINY))),
        float(np.log(max(extent / arm, _TINY))),
        float(np.log(max(steps / span, 1.0))),
        float(np.linalg.norm(net) / span),
        float(net[1] / span),
        float(net[2] / span),
        float(np.log(max(motion.peak_speed / arm, _TINY))),
        float(np.log(max(motion.mean_speed / arm, _TINY))),
        motion.reversals,
        motion.high_frequency,
        extreme(elevation, np.mean, -1.0),
        extreme(elevation, np.min, -1.0),
        extreme(elevation, np.max, -1.0),
        extreme(reach, np.mean, 0.0),
        extreme(reach, np.max, 0.0),
        extreme(outward, np.mean, 0.0),
        extreme(np.abs(outward), np.max, 0.0),
        extreme(other_elevation, np.max, -1.0),
        extreme(head_distance, np.min, 2.0),
        abs(turns),
        float(np.log(max(spread[0], _TINY**2) / max(spread[1], _TINY**2))),
        float(spread[1] / max(spread[2], _TINY**2)),
        corner_share(path),
    ]
    return np.asarray(values, dtype=float)
