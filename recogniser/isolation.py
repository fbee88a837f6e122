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
* The stream narrows the gesture space further (against false commands on everyday motion,
  ``docs/method-choices.md``): the raised hand must also be in front of the body
  (``min_forward``, along the facing direction given by the shoulders' yaw) and not far to
  the side (``max_lateral``), and with ``one_hand`` a window where two candidates are raised
  has no winner: mimes are made with one hand, the other arm hanging down.
* No qualifying candidate: no winner, and the window is "no gesture".
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .joints import HANDS
from .types import Reason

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
    **gates,
) -> BodyPart | None:
    """Pick the candidate joint carrying the gesture in a window, or None for no gesture.

    The gates (``raise_height``, ``min_raised_fraction``, ``min_forward``, ...) are those of
    :func:`find_gesturing_part`, which also says why there is no winner.
    """
    return find_gesturing_part(positions, joint_names, candidates, **gates)[0]


def find_gesturing_part(
    positions: np.ndarray,
    joint_names: Sequence[str],
    candidates: Sequence[str] = HANDS,
    raise_height: float = 0.05,
    min_raised_fraction: float = 0.9,
    regularisation: float = 1e-4,
    *,
    min_forward: float = -np.inf,
    yaw: float = 0.0,
    one_hand: bool = False,
    other_raised_fraction: float | None = None,
    max_lateral: float = np.inf,
) -> tuple[BodyPart | None, Reason]:
    """The candidate joint carrying the gesture in a window, and why there is none if not.

    Reasons (:class:`recogniser.types.Reason`): ``ARMS_AT_REST`` (no candidate raised),
    ``OUTSIDE_GESTURE_SPACE`` (raised but not in front of the body), ``BOTH_HANDS_RAISED``
    (``one_hand`` and two raised); ``CLASSIFIED`` when there is a winner.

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
    min_forward : float
        Metres in front of the reference joint (along the body's facing direction, see
        ``yaw``) a raised candidate must also be; ``-inf`` (default) switches this off.
    yaw : float
        The body's yaw (:func:`recogniser.normalise.body_yaw`), which fixes "in front".
    max_lateral : float
        Metres a raised candidate may be to either side of the reference joint (along the
        shoulder line); ``inf`` (default) switches this off.
    one_hand : bool
        Mimes are one-handed: when more than one candidate is raised, nothing qualifies.
    other_raised_fraction : float, optional
        With ``one_hand``: the fraction of frames in which a second candidate must be raised
        to count as raised (default ``min_raised_fraction``; lower is stricter).
    """
    index = {name: i for i, name in enumerate(joint_names)}
    reference = next((index[r] for r in REFERENCE_JOINTS if r in index), None)
    best: BodyPart | None = None
    qualified = False  # some candidate is raised (before the forward test)
    n_raised = 0  # candidates raised by the one-hand test's (possibly lower) fraction
    other = min_raised_fraction if other_raised_fraction is None else other_raised_fraction
    # Body-frame axes after undoing the yaw (rotate_about_vertical): x' = c x - s z, z' = s x + c z.
    sin, cos = np.sin(yaw), np.cos(yaw)
    for name in candidates:
        if name not in index:
            continue
        path = positions[:, index[name], :]
        if reference is not None:
            path = path - positions[:, reference, :]
            raised = path[:, 1] >= raise_height  # NaN compares False: untracked is not raised
        else:
            raised = ~np.isnan(path[:, 1])
        fraction = raised.mean()
        n_raised += int(fraction >= min(other, min_raised_fraction))
        if fraction < min_raised_fraction:
            continue
        qualified = True
        if reference is not None and (min_forward > -np.inf or max_lateral < np.inf):
            forward = sin * path[:, 0] + cos * path[:, 2]
            lateral = cos * path[:, 0] - sin * path[:, 2]
            inside = raised & (forward >= min_forward) & (np.abs(lateral) <= max_lateral)
            if inside.mean() < min_raised_fraction:
                continue
        entropy = differential_entropy(path, regularisation)
        if best is None or entropy > best.entropy:
            best = BodyPart(name, path, entropy)
    if one_hand and qualified and n_raised > 1:
        return None, Reason.BOTH_HANDS_RAISED
    if best is None:
        return None, Reason.OUTSIDE_GESTURE_SPACE if qualified else Reason.ARMS_AT_REST
    return best, Reason.CLASSIFIED
