"""Measures of a drawn hand path, for checking the ground truth against the motion.

* :func:`winding`: signed turns about a point, counter-clockwise about a plane's normal;
* :func:`by_arclength`: a path resampled at even steps along its length;
* :func:`is_closed_circle`: whether a path is a circle as a person draws one: it winds at
  least 0.8 turns about the best-fitting circle's centre (in its best-fitting plane), its
  radius stays within 35 % (5th to 95th percentile over the median), and its turning is
  spread along it (the sharpest quarter of 72 even steps holds under half of all the
  turning: a square's or a star's corners hold nearly all of it).
"""

from __future__ import annotations

import numpy as np

from .mimes import plane_basis


def winding(points: np.ndarray, centre: np.ndarray, normal: np.ndarray) -> float:
    """Signed turns of ``points`` ``(n, 3)`` about ``centre``, counter-clockwise about
    ``normal`` (right-hand rule)."""
    e1, e2 = plane_basis(np.asarray(normal, dtype=float) / np.linalg.norm(normal))
    rel = np.asarray(points) - centre
    angle = np.unwrap(np.arctan2(rel @ e2, rel @ e1))
    return float((angle[-1] - angle[0]) / (2 * np.pi))


def by_arclength(points: np.ndarray, n: int = 60) -> np.ndarray:
    """``n`` points evenly spaced along the path ``(m, 3)``, both ends included."""
    points = np.asarray(points, dtype=float)
    steps = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    grid = np.linspace(0.0, steps[-1], n)
    return np.stack([np.interp(grid, steps, points[:, i]) for i in range(3)], -1)


def is_closed_circle(points: np.ndarray) -> bool:
    """Whether the path ``(n, 3)`` is a drawn circle (criteria in the module docstring)."""
    resampled = by_arclength(points, 72)
    middle = resampled.mean(axis=0)
    _, _, axes = np.linalg.svd(resampled - middle)
    flat = (resampled - middle) @ axes[:2].T
    # the best circle through the points: x^2 + y^2 + D x + E y + F = 0, least squares
    design = np.column_stack([flat, np.ones(len(flat))])
    d, e, _ = np.linalg.lstsq(design, -np.sum(flat**2, axis=1), rcond=None)[0]
    flat = flat + np.array([d, e]) / 2
    radius = np.linalg.norm(flat, axis=1)
    angle = np.unwrap(np.arctan2(flat[:, 1], flat[:, 0]))
    turns = abs(angle[-1] - angle[0]) / (2 * np.pi)
    spread = (np.percentile(radius, 95) - np.percentile(radius, 5)) / np.median(radius)
    chords = flat[2:] - flat[:-2]
    heading = np.unwrap(np.arctan2(chords[:, 1], chords[:, 0]))
    turning = np.abs(np.diff(heading))
    sharpest = np.sort(turning)[::-1][: len(turning) // 4]
    return bool(turns >= 0.8 and spread < 0.35 and sharpest.sum() / turning.sum() < 0.5)
