"""The pose state vector: which joints, in which coordinates, and what the camera measures.

State (one arm, method.md section 4)
------------------------------------
``x = [u_1, v_1, w_1, ..., u_7, v_7, w_7]`` for the joints of :data:`ARM_JOINTS`: head,
neck, torso (mid-spine), and one arm's shoulder, elbow, wrist and hand. ``(u, v)`` are
pixels of the model's camera (:class:`tracker.body.CameraIntrinsics`, the thesis's
Kinect-like camera by default) and ``w = z * depth_scale`` is the joint's depth ``z``
(metres along the optical axis) in pixel-like units. ``depth_scale = f / 2.5 m`` makes a
1 cm step in depth and a 1 cm step sideways at 2.5 m weigh the same in the PCA, which
would otherwise ignore depth (metres) next to pixels.

The thesis's state also holds the torso and wrist here, beyond its list (hand, elbow,
shoulder, head, neck): the recogniser measures hands from the torso and its gates were
tuned on that joint, so the tracker must report it; both cost nothing after the PCA.

One model, both arms
--------------------
The model describes the subject's **right** arm. The left arm is its mirror image: a
person's left arm, mirrored about the camera's vertical plane (``u -> 2 c_x - u``), looks
like a right arm seen by a mirrored camera, and the virtual cameras are symmetric, so the
same model serves it (and is trained on both arms, mirrored). Arms move independently in
mimes (one hand gestures, the other hangs), which a per-arm model represents with K
components per arm rather than K x K pairs of arm poses.

Measurements
------------
Head, neck and hand ``(u, v)``: six rows of the state, :data:`MEASURED_ROWS`.
"""

from __future__ import annotations

import numpy as np

from recogniser.joints import JOINTS

ARM_JOINTS: tuple[str, ...] = ("head", "neck", "torso", "shoulder", "elbow", "wrist", "hand")
"""The joints of one arm's state, in state order (arm joints without their side)."""

SIDES: tuple[str, str] = ("right", "left")
"""The model's own side first; the other side is mirrored."""

SHARED_JOINTS: tuple[str, ...] = ("head", "neck", "torso")
"""Joints in both arms' states (the estimator averages the two estimates)."""

MEASURED_JOINTS: tuple[str, ...] = ("head", "neck", "hand")
"""The joints the image front end measures, in measurement order."""

STATE_DIM = 3 * len(ARM_JOINTS)

MEASURED_ROWS: np.ndarray = np.array(
    [3 * ARM_JOINTS.index(joint) + axis for joint in MEASURED_JOINTS for axis in (0, 1)]
)
"""State rows of the measured ``(u, v)``: head u, head v, neck u, neck v, hand u, hand v."""

DEFAULT_DEPTH_DISTANCE = 2.5
"""Metres at which a depth step and a sideways step weigh the same (``depth_scale = f / this``)."""


def canonical_names(side: str) -> tuple[str, ...]:
    """The canonical joint names (:data:`recogniser.joints.JOINTS`) of one side's state."""
    if side not in SIDES:
        raise ValueError(f"side must be one of {SIDES}, got {side!r}")
    return tuple(j if j in SHARED_JOINTS else f"{j}_{side}" for j in ARM_JOINTS)


def canonical_columns(side: str) -> np.ndarray:
    """Indices into :data:`recogniser.joints.JOINTS` of one side's state joints."""
    return np.array([JOINTS.index(name) for name in canonical_names(side)])


def to_state(pixels: np.ndarray, depth: np.ndarray, depth_scale: float) -> np.ndarray:
    """State vectors ``(..., 21)`` from per-joint pixels ``(..., 7, 2)`` and depths ``(..., 7)``."""
    stacked = np.concatenate([pixels, (depth * depth_scale)[..., None]], axis=-1)
    return stacked.reshape(*stacked.shape[:-2], STATE_DIM)


def from_state(state: np.ndarray, depth_scale: float) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of :func:`to_state`: pixels ``(..., 7, 2)`` and depths ``(..., 7)``."""
    joints = np.asarray(state, float).reshape(*np.shape(state)[:-1], len(ARM_JOINTS), 3)
    return joints[..., :2], joints[..., 2] / depth_scale


def mirror_u(u: np.ndarray, cx: float) -> np.ndarray:
    """Mirror image columns about the principal point (its own inverse)."""
    return 2.0 * cx - np.asarray(u, float)
