"""Isolating the body part that carries the gesture (seed 3.2, "maximum information criterion").

The seed names the criterion but does not define it (method.md 3.1). Ours:

* Candidates (by default the two hands) are taken **relative to a reference joint** (the
  torso, else the neck), so that whole-body sway and walking cancel.
* A candidate is **in the gesture space** in a frame when it is raised: at least
  ``raise_height`` metres above the reference. Arms hanging at rest are not gesturing; this
  is how a *held-still raised hand* (hover) differs from a *still body* (no gesture).
  A candidate qualifies for a window only if it is tracked and raised in at least
  ``min_raised_fraction`` of the window's frames: this also keeps the preparation (raising
  the hand) and retraction (lowering it) phases out, so they are not read as take-off/land.
* Among qualifying candidates, the one with the most information wins: the differential
  entropy of its positions under a Gaussian, ``h = 0.5 log det(2 pi e (Cov + eps I))``, with
  ``eps`` regularising a still joint's near-singular covariance.
* No qualifying candidate: no winner, and the window is "no gesture".
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .joints import HANDS

REFERENCE_JOINTS: tuple[str, ...] = ("torso", "neck")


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
    """The isolated body part of one window."""

    joint: str
    path: np.ndarray  # (T, 3) relative to the reference joint, NaN where untracked
    entropy: float


def isolate_body_part(
    positions: np.ndarray,
    joint_names: Sequence[str],
    candidates: Sequence[str] = HANDS,
    raise_height: float = 0.05,
    min_raised_fraction: float = 0.9,
    regularisation: float = 1e-4,
) -> BodyPart | None:
    """Pick the candidate joint carrying the gesture in a window, or None for no gesture.

    Parameters
    ----------
    positions : array of shape (T, J, 3)
        The window's frames, canonical frame, NaN where untracked.
    joint_names : sequence of str
        Names of the J joints.
    candidates : sequence of str
        Joints that may carry a gesture; those absent from ``joint_names`` are skipped.
    raise_height : float
        Metres above the reference joint a candidate must be to count as raised. Ignored
        (everything counts as raised) when no reference joint is present.
    min_raised_fraction : float
        Fraction of the window's frames in which the candidate must be tracked and raised.
    regularisation : float
        Covariance regulariser for the entropy (m^2).
    """
    index = {name: i for i, name in enumerate(joint_names)}
    reference = next((index[r] for r in REFERENCE_JOINTS if r in index), None)
    best: BodyPart | None = None
    for name in candidates:
        if name not in index:
            continue
        path = positions[:, index[name], :]
        if reference is not None:
            path = path - positions[:, reference, :]
            raised = path[:, 1] >= raise_height  # NaN compares False: untracked is not raised
        else:
            raised = ~np.isnan(path[:, 1])
        if raised.mean() < min_raised_fraction:
            continue
        entropy = differential_entropy(path, regularisation)
        if best is None or entropy > best.entropy:
            best = BodyPart(name, path, entropy)
    return best
