"""The flat pose estimator: a fixed body model placed on the measured face and hands.

**The fallback and reference, not the thesis tracker.** It has no motion model and no
pose prior: each frame's 3D pose is a direct geometric reading of that frame's
measurement. It is what ``--backend flat`` runs, the stand-in for ``--backend thesis``
until :mod:`tracker.thesis` is installed, and the baseline the thesis's filter must beat.

Model (OpenCV camera frame: x right, y down, z forward, metres; then
:func:`~tracker.body.camera_to_canonical`):

* **Depth** from the face: ``Z = f_y * FACE_HEIGHT_M / face_height_px``, smoothed
  exponentially (``depth_smoothing``, Haar box sizes jitter by ~5%). ``FACE_HEIGHT_M`` =
  0.16 m makes the thesis's neck rule (neck 1.15 face heights below the face centre) match
  MSRC-12's median Kinect head-to-neck distance of 0.185 m.
* **Head, neck**: the measured pixels back-projected at depth ``Z``.
* **Shoulders, torso**: fixed offsets from the neck, from MSRC-12's medians: shoulders
  0.16 m to each side and 0.10 m below the neck, torso (mid-spine) 0.34 m below, all in
  the image plane: the person is assumed to face the camera.
* **Hands**: on the pixel's viewing ray, at ``ARM_REACH`` = 0.45 m from the shoulder,
  the solution nearer the camera (gesturing hands are in front of the body); a ray that
  passes farther than that from the shoulder (an arm hanging or stretched sideways) gives
  the ray's point nearest the shoulder. 0.45 m rather than the full 0.54 m arm, so a
  hand held in front of the chest is ~0.35 m in front of it rather than at arm's length.
* **Elbows**: two-link inverse kinematics (upper arm 0.27 m, forearm to the hand 0.30 m,
  MSRC-12 medians), the elbow on its circle at the point most down and out (gravity).
* **Wrists**: 0.075 m from the hand towards the elbow.

While the face coasts (the measurement's head is NaN but the person is still tracked),
the last head, neck and depth are held. Hands are never held: a hand not measured in a
frame is NaN in that frame's pose.
"""

from __future__ import annotations

import numpy as np

from recogniser.joints import JOINTS

from ..body import BodyMeasurement, BodyPose, CameraIntrinsics, camera_to_canonical

FACE_HEIGHT_M = 0.16
SHOULDER_OFFSET_M = (0.16, 0.10)  # sideways, down from the neck
TORSO_BELOW_NECK_M = 0.34
ARM_REACH = 0.45
UPPER_ARM_M = 0.27
FOREARM_M = 0.30
WRIST_FROM_HAND_M = 0.075
_INDEX = {name: i for i, name in enumerate(JOINTS)}


class FlatPoseEstimator:
    """A fixed body model on the measured head, neck and hands (see the module docstring).

    Parameters
    ----------
    intrinsics : CameraIntrinsics
        The camera (its focal length gives the depth from the face size).
    depth_smoothing : float
        Weight of a new depth reading in the exponential average, in (0, 1].
    """

    def __init__(self, intrinsics: CameraIntrinsics | None = None, depth_smoothing: float = 0.2):
        if not 0.0 < depth_smoothing <= 1.0:
            raise ValueError(f"depth_smoothing must be in (0, 1], got {depth_smoothing}")
        self.intrinsics = intrinsics if intrinsics is not None else CameraIntrinsics()
        self.depth_smoothing = float(depth_smoothing)
        self.reset()

    def reset(self) -> None:
        self._depth: float | None = None
        self._head_px: np.ndarray | None = None
        self._neck_px: np.ndarray | None = None

    def _ray(self, pixel: np.ndarray) -> np.ndarray:
        k = self.intrinsics
        return np.array([(pixel[0] - k.cx) / k.fx, (pixel[1] - k.cy) / k.fy, 1.0])

    def _project(self, point: np.ndarray) -> np.ndarray:
        k = self.intrinsics
        if not np.isfinite(point).all() or point[2] <= 0:
            return np.full(2, np.nan)
        return np.array([k.fx * point[0] / point[2] + k.cx, k.fy * point[1] / point[2] + k.cy])

    def step(self, measurement: BodyMeasurement) -> BodyPose:
        m = measurement
        if m.has_face and np.isfinite(m.face_height) and m.face_height > 0:
            reading = self.intrinsics.fy * FACE_HEIGHT_M / m.face_height
            a = self.depth_smoothing
            self._depth = reading if self._depth is None else (1 - a) * self._depth + a * reading
            self._head_px, self._neck_px = np.asarray(m.head, float), np.asarray(m.neck, float)
            state = "tracking"
        elif self._depth is not None:
            state = "coasting"
        else:
            return BodyPose.lost(m.time, "no face yet")
        assert self._head_px is not None and self._neck_px is not None
        depth = self._depth
        camera = np.full((len(JOINTS), 3), np.nan)
        head = self._ray(self._head_px) * depth
        neck = self._ray(self._neck_px) * depth
        camera[_INDEX["head"]] = head
        camera[_INDEX["neck"]] = neck
        camera[_INDEX["torso"]] = neck + [0.0, TORSO_BELOW_NECK_M, 0.0]
        for side, sign in (("left", 1.0), ("right", -1.0)):
            # The subject's left is the camera's +x (they face the camera).
            shoulder = neck + [sign * SHOULDER_OFFSET_M[0], SHOULDER_OFFSET_M[1], 0.0]
            camera[_INDEX[f"shoulder_{side}"]] = shoulder
            pixel = getattr(m, f"hand_{side}")
            if not np.isfinite(pixel).all():
                continue
            hand = _on_ray_at_reach(self._ray(np.asarray(pixel, float)), shoulder, ARM_REACH)
            elbow = _elbow(shoulder, hand, sign)
            forearm = elbow - hand
            wrist = hand + WRIST_FROM_HAND_M * forearm / max(np.linalg.norm(forearm), 1e-9)
            camera[_INDEX[f"hand_{side}"]] = hand
            camera[_INDEX[f"elbow_{side}"]] = elbow
            camera[_INDEX[f"wrist_{side}"]] = wrist
        pixels = np.array([self._project(p) for p in camera])
        return BodyPose(m.time, camera_to_canonical(camera), pixels, True, state)


def _on_ray_at_reach(ray: np.ndarray, centre: np.ndarray, reach: float) -> np.ndarray:
    """The point ``s * ray`` at distance ``reach`` from ``centre`` nearest the camera, or the
    ray's point nearest ``centre`` when the ray passes farther than ``reach``."""
    direction = ray / np.linalg.norm(ray)
    along = float(direction @ centre)  # distance along the ray to the point nearest centre
    miss2 = float(centre @ centre) - along**2
    if miss2 >= reach**2:
        return direction * along
    return direction * (along - np.sqrt(reach**2 - miss2))


def _elbow(shoulder: np.ndarray, hand: np.ndarray, sign: float) -> np.ndarray:
    """Two-link IK: the elbow between ``shoulder`` and ``hand``, bent down and outwards."""
    span = hand - shoulder
    d = float(np.linalg.norm(span))
    if d < 1e-6:
        return shoulder + [sign * UPPER_ARM_M, 0.0, 0.0]
    u = span / d
    if d >= UPPER_ARM_M + FOREARM_M:
        return shoulder + UPPER_ARM_M * u
    a = (UPPER_ARM_M**2 - FOREARM_M**2 + d**2) / (2 * d)
    r = np.sqrt(max(UPPER_ARM_M**2 - a**2, 0.0))
    bend = np.array([0.5 * sign, 1.0, 0.0])  # out and down (camera y is down)
    normal = bend - (bend @ u) * u
    if np.linalg.norm(normal) < 1e-6:
        normal = np.array([sign, 0.0, 0.0]) - u[0] * sign * u
    return shoulder + a * u + r * normal / np.linalg.norm(normal)
