"""Human-to-robot normalisation: make a hand's path and a flight comparable.

A mime and a flight differ in position, scale, rate and frame (seed 3, intro). We make them
alike in four steps, the same code for both, with a source-specific scale floor:

1. **Axes.** Both are already in the canonical frame (x right, y up, z towards the camera;
   :mod:`recogniser.joints`). A person need not face the camera squarely, so a human hand
   path is first rotated about the vertical so that the shoulder line lies along x
   (:func:`body_yaw`): "towards the person" is then always ``-z``, whatever the camera's
   placement. The mapping from a person's mime to a flight is therefore
   ``hand x (the person's left as seen by a facing camera) -> flight x``,
   ``hand up -> flight up``, ``hand towards the person -> flight towards the user`` (summon).
   Flights use the user-centred frame of :func:`recogniser.joints.ned_to_canonical`.
2. **Rate.** Resample to the fixed length ``l`` by time (:mod:`recogniser.resample`).
3. **Position.** Subtract the start point (or the mean).
4. **Scale.** Divide by the path's extent (largest per-axis range), but never by less than
   a floor: 0.15 m for a hand, 1 m for a vehicle. Without the floor a still hand's tremor
   or a hovering drone's drift would be blown up to the size of a full gesture; with it,
   hovering stays small in both domains (seed: the domains "differ in scale").
"""

from __future__ import annotations

import numpy as np

HUMAN_SCALE_FLOOR = 0.15
"""Metres: hand paths smaller than this are treated as (nearly) still."""
ROBOT_SCALE_FLOOR = 1.0
"""Metres: flights smaller than this are treated as (nearly) hovering."""


def normalise_path(path: np.ndarray, scale_floor: float, origin: str = "start") -> np.ndarray:
    """Remove position and scale from a resampled path ``(l, 3)``.

    Parameters
    ----------
    path : array of shape (l, 3)
    scale_floor : float
        Smallest extent divided by (metres).
    origin : {"start", "mean"}
        Which point becomes the origin.

    Examples
    --------
    >>> normalise_path(np.array([[0.0, 1.0, 0.0], [0.0, 3.0, 0.0]]), 1.0)[:, 1].tolist()
    [0.0, 1.0]
    """
    if origin == "start":
        shifted = path - path[0]
    elif origin == "mean":
        shifted = path - path.mean(axis=0)
    else:
        raise ValueError(f"origin must be 'start' or 'mean', got {origin!r}")
    extent = float(np.max(path.max(axis=0) - path.min(axis=0)))
    return shifted / max(extent, scale_floor)


def body_yaw(shoulder_left: np.ndarray, shoulder_right: np.ndarray) -> float:
    """Yaw (radians, about +y) of the shoulder line from the canonical x axis.

    Uses the mean over the frames where both shoulders are tracked; 0 if none are. A person
    facing the camera has their left shoulder at larger x, so the yaw is then 0.
    """
    line = np.asarray(shoulder_left, float) - np.asarray(shoulder_right, float)
    line = line[~np.isnan(line).any(axis=1)] if line.ndim == 2 else line[None]
    if line.size == 0:
        return 0.0
    mean = line.mean(axis=0)
    # A rotation by +yaw about y takes x towards -z.
    return float(np.arctan2(-mean[2], mean[0]))


def rotate_about_vertical(path: np.ndarray, yaw: float) -> np.ndarray:
    """Rotate points ``(..., 3)`` by ``-yaw`` about +y, undoing a body turned by ``yaw``."""
    c, s = np.cos(yaw), np.sin(yaw)
    # R_y(-yaw): x' = c x - s z, z' = s x + c z
    rotation = np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])
    return np.asarray(path, float) @ rotation.T
