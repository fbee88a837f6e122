"""The canonical upper-body joint set and coordinate frame shared by every part of pantomime.

Every importer, the tracker and the simulator map their data into this one description so
that a gesture recorded with a Kinect, one estimated from a webcam and a flight recorded by
the simulator look alike to the recogniser.

Joints
------
``head, neck, shoulder_left, shoulder_right, elbow_left, elbow_right, wrist_left,
wrist_right, hand_left, hand_right, torso``. *Left* and *right* are the subject's own.
``torso`` is the middle of the spine (Kinect "spine"), the reference that body-relative
features are taken from. A robot flight is a track of the single pseudo-joint ``vehicle``.

Coordinate frame (the "canonical frame")
----------------------------------------
Right-handed, metres, as seen by a camera that faces the subject:

* ``x`` to the camera's right (the subject's left when they face the camera),
* ``y`` up, against gravity,
* ``z`` out of the scene towards the camera (so the subject moving a hand towards their own
  body moves it along ``-z``).

This is the OpenGL camera convention. A Kinect's skeleton space has ``x`` to the camera's
left and ``z`` into the scene, so ``x_canonical = -x_kinect``, ``z_canonical = -z_kinect``
(two flips: still right-handed). For a vehicle's local NED frame, ``x = east``,
``y = -down``, ``z = -north`` (see :func:`ned_to_canonical`).
"""

from __future__ import annotations

import numpy as np

JOINTS: tuple[str, ...] = (
    "head",
    "neck",
    "shoulder_left",
    "shoulder_right",
    "elbow_left",
    "elbow_right",
    "wrist_left",
    "wrist_right",
    "hand_left",
    "hand_right",
    "torso",
)
"""Canonical upper-body joints, in canonical order."""

VEHICLE = "vehicle"
"""The pseudo-joint of a robot flight track."""

KNOWN_JOINTS: frozenset[str] = frozenset((*JOINTS, VEHICLE))

HANDS: tuple[str, str] = ("hand_left", "hand_right")
"""The joints that usually carry a pantomimic gesture."""

# The rotation from a vehicle's local NED frame (north, east, down) to the canonical frame.
_NED_TO_CANONICAL = np.array(
    [
        [0.0, 1.0, 0.0],  # x = east
        [0.0, 0.0, -1.0],  # y = up = -down
        [-1.0, 0.0, 0.0],  # z = -north
    ]
)

# Kinect skeleton space (x to the camera's left, y up, z into the scene) to canonical.
_KINECT_TO_CANONICAL = np.diag([-1.0, 1.0, -1.0])


def ned_to_canonical(ned: np.ndarray) -> np.ndarray:
    """Map positions ``(..., 3)`` from a local NED frame into the canonical frame."""
    return np.asarray(ned, dtype=float) @ _NED_TO_CANONICAL.T


def canonical_to_ned(xyz: np.ndarray) -> np.ndarray:
    """Inverse of :func:`ned_to_canonical`."""
    return np.asarray(xyz, dtype=float) @ _NED_TO_CANONICAL


def kinect_to_canonical(kinect: np.ndarray) -> np.ndarray:
    """Map positions ``(..., 3)`` from Kinect skeleton space into the canonical frame."""
    return np.asarray(kinect, dtype=float) @ _KINECT_TO_CANONICAL.T
