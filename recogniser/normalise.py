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


def level_plane(path: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Turn a path ``(l, 3)`` so that the plane it moves in is level; also its spread.

    The plane is the one the path's principal axes span: its normal is the eigenvector of
    the smallest eigenvalue of the scatter matrix, turned onto ``y`` by the smallest rotation
    (Rodrigues), normal pointing up, so a level path stays as it is. Returns the turned path
    and the scatter eigenvalues, ascending (m^2; their ratios say how planar and how round
    the path is).

    Examples
    --------
    >>> s = np.linspace(0, 2 * np.pi, 9)
    >>> upright = np.column_stack([np.cos(s), np.sin(s), np.zeros_like(s)])
    >>> level, spread = level_plane(upright)
    >>> bool(np.allclose(level[:, 1], level[0, 1]))
    True
    """
    points = np.asarray(path, float)
    centred = points - points.mean(axis=0)
    spread, axes = np.linalg.eigh(centred.T @ centred)
    normal = axes[:, 0] if axes[1, 0] >= 0 else -axes[:, 0]
    up = np.array([0.0, 1.0, 0.0])
    axis = np.cross(normal, up)
    sine, cosine = float(np.linalg.norm(axis)), float(normal @ up)
    if sine < 1e-9:
        return points.copy(), spread
    k = axis / sine
    cross = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    rotation = np.eye(3) + sine * cross + (1.0 - cosine) * cross @ cross  # R n = up
    return points @ rotation.T, spread


def winding(level: np.ndarray) -> np.ndarray:
    """The unwrapped angle (radians) of a level path ``(n, 3)`` about its centre (the middle
    of its extent in x and z), per sample: ``(angle[-1] - angle[0]) / 2 pi`` is the turns."""
    centre = 0.5 * (level.max(axis=0) + level.min(axis=0))
    relative = level - centre
    return np.unwrap(np.arctan2(relative[:, 2], relative[:, 0]))


def newest_turns(level: np.ndarray, turns: float) -> tuple[np.ndarray, float]:
    """The newest ``turns`` turns of a level path (samples evenly spaced in time), and how
    many turns the whole path made. A path that turns less than 1.1 ``turns`` is kept whole.
    """
    angle = winding(level)
    made = float((angle[-1] - angle[0]) / (2 * np.pi))
    if abs(made) <= 1.1 * turns:
        return level, made
    first = int(np.flatnonzero(np.abs(angle[-1] - angle) <= 2 * np.pi * turns)[0])
    return level[first:], made


def newest_stroke(path: np.ndarray, dt: float, min_speed: float = 0.05) -> tuple[np.ndarray, int]:
    """The newest stroke of a to-and-fro path ``(n, 3)`` sampled every ``dt`` s, and how many
    times the motion reversed along its main axis.

    A repeated motion (beckoning: pull, return, pull) mimes its behaviour in each stroke,
    and its newest stroke is the one that ends now. Reversals are sign changes of the
    velocity along the path's main axis (smoothed over three samples), counting only samples
    moving faster than ``min_speed`` m/s. A path with fewer than two reversals is kept whole.
    """
    points = np.asarray(path, float)
    if len(points) < 5:
        return points, 0
    kernel = np.ones(3) / 3.0
    smooth = np.column_stack([np.convolve(points[:, k], kernel, mode="valid") for k in range(3)])
    centred = smooth - smooth.mean(axis=0)
    axis = np.linalg.eigh(centred.T @ centred)[1][:, -1]
    along = np.diff(smooth, axis=0) @ axis / dt
    moving = np.flatnonzero(np.abs(along) > min_speed)
    changes = moving[1:][np.diff(np.sign(along[moving])) != 0]
    if len(changes) < 2:
        return points, len(changes)
    first = int(changes[-1]) + 1  # velocity sample k spans smooth k..k+1, i.e. path k+1..k+2
    return points[min(first, len(points) - 4) :], len(changes)
