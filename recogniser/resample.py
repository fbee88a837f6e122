"""Resampling a trajectory to a fixed number of samples by time.

Every feature extractor needs equal-length trajectories (seed 2.4: "time series can be easily
interpolated to obtain sequences of fixed length"). We interpolate linearly *by timestamp*,
not by index, so uneven frame spacing (dropped frames, jittery webcams, 30 Hz human vs 20 Hz
flight logs) does not distort the shape. Frames where the point is missing (``NaN``) are
skipped, so short tracking gaps are bridged by the interpolation; a gap longer than
``max_gap`` seconds is an error, because bridging it would invent motion.
"""

from __future__ import annotations

import numpy as np


class GapError(ValueError):
    """The trajectory has too few valid samples, or a gap too long to bridge."""


def resample(
    times: np.ndarray,
    points: np.ndarray,
    length: int,
    start: float | None = None,
    end: float | None = None,
    max_gap: float | None = None,
) -> np.ndarray:
    """Resample a trajectory onto ``length`` evenly spaced instants.

    Parameters
    ----------
    times : array of shape (T,)
        Increasing timestamps in seconds.
    points : array of shape (T, d)
        Positions; rows with any ``NaN`` are treated as missing.
    length : int
        Number of output samples ``l`` (>= 2).
    start, end : float, optional
        The span to resample; defaults to the first and last valid sample. Outside the valid
        samples the nearest valid value is held.
    max_gap : float, optional
        Largest tolerated time between consecutive valid samples, in seconds.

    Returns
    -------
    array of shape (length, d)

    Examples
    --------
    >>> resample(np.array([0.0, 1.0, 3.0]), np.array([[0.0], [1.0], [3.0]]), 4).ravel()
    array([0., 1., 2., 3.])
    """
    if length < 2:
        raise ValueError(f"length must be at least 2, got {length}")
    times = np.asarray(times, dtype=float)
    points = np.asarray(points, dtype=float)
    if points.ndim == 1:
        points = points[:, None]
    valid = ~np.isnan(points).any(axis=1)
    if valid.sum() < 2:
        raise GapError(f"need at least 2 tracked samples, got {int(valid.sum())}")
    t = times[valid]
    p = points[valid]
    if max_gap is not None:
        gaps = np.diff(t)
        if gaps.size and gaps.max() > max_gap:
            i = int(np.argmax(gaps))
            raise GapError(
                f"tracking gap of {gaps[i]:.3f} s (from t={t[i]:.3f} s) exceeds {max_gap} s"
            )
    t0 = t[0] if start is None else start
    t1 = t[-1] if end is None else end
    grid = np.linspace(t0, t1, length)
    return np.column_stack([np.interp(grid, t, p[:, k]) for k in range(p.shape[1])])


def resample_collection(
    trajectories: list[tuple[np.ndarray, np.ndarray]], length: int
) -> np.ndarray:
    """Resample ``(times, points)`` pairs into one array ``(n, d, length)``.

    The returned layout is the collection shape used by every estimator here (and by aeon):
    ``(n_cases, n_channels, n_timepoints)``.
    """
    return np.stack([resample(t, p, length).T for t, p in trajectories])
