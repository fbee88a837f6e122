"""Kinect skeleton joint orders and their mapping onto the canonical joints.

Both SDKs name joints after the *subject's own* side: ``ShoulderLeft`` is the subject's left
shoulder, which a camera facing the subject sees on its right, i.e. at smaller Kinect ``x``
(Kinect ``x`` points to the camera's left) and so at larger canonical ``x`` after
:func:`recogniser.joints.kinect_to_canonical`. The real-data tests check this (shoulders,
and the feet pointing at the camera).
"""

from __future__ import annotations

import numpy as np

from recogniser.joints import JOINTS, kinect_to_canonical

KINECT_V1_JOINTS: tuple[str, ...] = (
    "HipCenter",
    "Spine",
    "ShoulderCenter",
    "Head",
    "ShoulderLeft",
    "ElbowLeft",
    "WristLeft",
    "HandLeft",
    "ShoulderRight",
    "ElbowRight",
    "WristRight",
    "HandRight",
    "HipLeft",
    "KneeLeft",
    "AnkleLeft",
    "FootLeft",
    "HipRight",
    "KneeRight",
    "AnkleRight",
    "FootRight",
)
"""Kinect for Windows v1 ``NUI_SKELETON_POSITION_INDEX`` order (MSRC-12, UTKinect)."""

KINECT_V2_JOINTS: tuple[str, ...] = (
    "SpineBase",
    "SpineMid",
    "Neck",
    "Head",
    "ShoulderLeft",
    "ElbowLeft",
    "WristLeft",
    "HandLeft",
    "ShoulderRight",
    "ElbowRight",
    "WristRight",
    "HandRight",
    "HipLeft",
    "KneeLeft",
    "AnkleLeft",
    "FootLeft",
    "HipRight",
    "KneeRight",
    "AnkleRight",
    "FootRight",
    "SpineShoulder",
    "HandTipLeft",
    "ThumbLeft",
    "HandTipRight",
    "ThumbRight",
)
"""Kinect for Windows v2 ``JointType`` order."""

LIMBS: dict[str, str] = {  # the arm joints, canonical name -> Kinect SDK name
    "shoulder_left": "ShoulderLeft",
    "shoulder_right": "ShoulderRight",
    "elbow_left": "ElbowLeft",
    "elbow_right": "ElbowRight",
    "wrist_left": "WristLeft",
    "wrist_right": "WristRight",
    "hand_left": "HandLeft",
    "hand_right": "HandRight",
}

V1_TO_CANONICAL: dict[str, str] = {
    "head": "Head",
    "neck": "ShoulderCenter",
    "torso": "Spine",
    **LIMBS,
}
"""Canonical joint -> Kinect v1 joint."""

V2_TO_CANONICAL: dict[str, str] = {
    "head": "Head",
    # SpineShoulder, not Neck: it sits between the shoulders like v1's ShoulderCenter, so
    # the same gesture gives the same neck from either sensor. (v2's Neck is ~10 cm higher.)
    "neck": "SpineShoulder",
    "torso": "SpineMid",
    **LIMBS,
}
"""Canonical joint -> Kinect v2 joint."""


def skeleton_to_canonical(
    xyz: np.ndarray, tracked: np.ndarray, order: tuple[str, ...], mapping: dict[str, str]
) -> np.ndarray:
    """Pick the canonical joints out of Kinect skeletons and move them to the canonical frame.

    Parameters
    ----------
    xyz : array (T, K, 3)
        Kinect skeleton-space positions in the sensor's joint ``order``.
    tracked : array (T, K) of bool
        False where the sensor did not track the joint; those become ``NaN``.
    order, mapping
        The sensor's joint order and the canonical -> sensor joint names.

    Returns
    -------
    array (T, len(JOINTS), 3)
        Positions of :data:`recogniser.joints.JOINTS`, in that order.
    """
    columns = [order.index(mapping[joint]) for joint in JOINTS]
    positions = kinect_to_canonical(xyz[:, columns, :])
    positions[~tracked[:, columns]] = np.nan
    return positions
