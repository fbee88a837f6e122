"""Isolating the body part that carries the gesture (seed 3.2, "maximum information criterion").

The seed names the criterion but does not define it (method.md 3.1). Ours:

* Candidates (by default the two hands) are taken in the **body frame**
  (:mod:`recogniser.body_frame`: relative to the shoulder centre, else the neck, else the
  torso, whichever the data has), so that whole-body sway and walking cancel. A recording
  with none of them (NATOPS has only the arms) is taken as it is.
* A candidate qualifies if it is tracked and *active* (raised to ``active_elevation`` arm
  lengths from its shoulder or higher) in at least ``min_active_fraction`` of the frames.
* Among qualifying candidates, the one with the most information wins: the differential
  entropy of its positions under a Gaussian, ``h = 0.5 log det(2 pi e (Cov + eps I))``, with
  ``eps`` regularising a still joint's near-singular covariance.
* No qualifying candidate: no winner.

The stream (:mod:`recogniser.observe`) applies the same body frame and activity test per
window, with its one-hand rule on top.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .body_frame import body_frame
from .joints import HANDS


def differential_entropy(points: np.ndarray, regularisation: float = 1e-4) -> float:
    """Gaussian differential entropy (nats) of points ``(T, 3)``; NaN rows are ignored.

    ``regularisation`` (m^2) is added to the covariance diagonal: with the default 1e-4, a
    perfectly still point has ``h = 1.5 log(2 pi e 1e-4) ≈ -9.3``.
    """
    points = np.asarray(points, float)
    points = points[~np.isnan(points).any(axis=1)]
    d = points.shape[1] if points.ndim == 2 else 3
    if points.shape[0] < 2:
        covariance = np.zeros((d, d))
    else:
        covariance = np.cov(points, rowvar=False).reshape(d, d)
    _, logdet = np.linalg.slogdet(2 * np.pi * np.e * (covariance + regularisation * np.eye(d)))
    return 0.5 * float(logdet)


@dataclass(frozen=True)
class BodyPart:
    """The isolated body part: its joint, its path ``(T, 3)`` in the body frame (NaN where
    untracked; the camera frame if the recording has no body to refer to) and its entropy."""

    joint: str
    path: np.ndarray
    entropy: float


def isolate_body_part(
    positions: np.ndarray,
    joint_names: Sequence[str],
    candidates: Sequence[str] = HANDS,
    active_elevation: float = -0.6,
    min_active_fraction: float = 0.8,
    regularisation: float = 1e-4,
) -> BodyPart | None:
    """Pick the candidate joint carrying the gesture in frames ``(T, J, 3)``, or None.

    Parameters
    ----------
    positions : array of shape (T, J, 3)
        Canonical frame, NaN where untracked.
    joint_names : sequence of str
        Names of the J joints.
    candidates : sequence of str
        Joints that may carry a gesture; those absent from ``joint_names`` are skipped.
    active_elevation : float
        Arm lengths from the shoulder (-1 hanging, 0 level) a candidate must reach to count
        as active in a frame; ignored when the recording has no body to refer to.
    min_active_fraction : float
        Fraction of the frames in which the candidate must be tracked and active.
    regularisation : float
        Covariance regulariser for the entropy (m^2).
    """
    present = [c for c in candidates if c in joint_names]
    if not present:
        return None
    body = body_frame(positions, joint_names, present, min_coverage=0.5)
    best: BodyPart | None = None
    for name in present:
        hand = body.hands[name]
        if body.reference is None:
            path = positions[:, list(joint_names).index(name)]
            active = ~np.isnan(path).any(axis=1)
        else:
            path = hand.path
            active = hand.tracked & (hand.elevation >= active_elevation)
        if active.mean() < min_active_fraction:
            continue
        entropy = differential_entropy(path, regularisation)
        if best is None or entropy > best.entropy:
            best = BodyPart(name, path, entropy)
    return best
