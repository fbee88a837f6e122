"""What the camera trackers pass between their stages: 2D measurements in, a body pose out.

A camera tracker has two halves (seed figure 1.1):

* an **image front end** (:mod:`tracker.camera`, OpenCV) finds the person in a frame and
  reports pixel measurements: the head and neck from the face, the hands from skin blobs
  (:class:`BodyMeasurement`);
* a **pose estimator** turns measurements into a 3D upper body (:class:`BodyPose`): the
  thesis's mixture-of-OU particle filter (:mod:`tracker.thesis`), or a learnt pose model
  that reads the image itself (BlazePose), which then produces the pose directly.

Both halves meet here so that each can be tested without the other. Everything is numpy.

Frames
------
Pixels are OpenCV's: ``u`` to the right, ``v`` down, origin at the top-left pixel centre.
A pose's joints are in pantomime's canonical frame (:mod:`recogniser.joints`: x right, y up,
z towards the camera, metres) **with the camera at the origin**, so a person 2.5 m in front
of the camera has ``z ≈ -2.5``. The OpenCV camera frame (x right, y down, z forward) maps to
it by flipping y and z (:func:`camera_to_canonical`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from recogniser.joints import JOINTS

_CAMERA_TO_CANONICAL = np.diag([1.0, -1.0, -1.0])


def camera_to_canonical(points: np.ndarray) -> np.ndarray:
    """Points ``(..., 3)`` from the OpenCV camera frame (y down, z forward) to canonical."""
    return np.asarray(points, dtype=float) @ _CAMERA_TO_CANONICAL.T


def canonical_to_camera(points: np.ndarray) -> np.ndarray:
    """Inverse of :func:`camera_to_canonical` (the same flip)."""
    return np.asarray(points, dtype=float) @ _CAMERA_TO_CANONICAL.T


@dataclass(frozen=True)
class CameraIntrinsics:
    """A pinhole camera: focal length and principal point in pixels, image size.

    The default is the Kinect-like camera of the thesis (f = 525 px, c = (319.5, 239.5)) at
    640x480; :meth:`scaled` gives the same field of view at another resolution.
    """

    fx: float = 525.0
    fy: float = 525.0
    cx: float = 319.5
    cy: float = 239.5
    width: int = 640
    height: int = 480

    @property
    def matrix(self) -> np.ndarray:
        """``K`` (3x3)."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def scaled(self, width: int, height: int) -> CameraIntrinsics:
        sx, sy = width / self.width, height / self.height
        return CameraIntrinsics(
            self.fx * sx,
            self.fy * sy,
            (self.cx + 0.5) * sx - 0.5,
            (self.cy + 0.5) * sy - 0.5,
            width,
            height,
        )


def _no_point() -> np.ndarray:
    return np.full(2, np.nan)


@dataclass(frozen=True)
class BodyMeasurement:
    """One frame's pixel measurements of a person; NaN where nothing was measured.

    Attributes
    ----------
    time : float
        Seconds on the source's clock.
    head, neck : ndarray (2,)
        ``(u, v)`` of the face centre and of the neck below it.
    hand_left, hand_right : ndarray (2,)
        ``(u, v)`` of the subject's own left and right hand (a person facing the camera has
        their right hand on the image's left).
    face_height : float
        Height of the face box in pixels (a scale cue; NaN without a face).
    """

    time: float
    head: np.ndarray = field(default_factory=_no_point)
    neck: np.ndarray = field(default_factory=_no_point)
    hand_left: np.ndarray = field(default_factory=_no_point)
    hand_right: np.ndarray = field(default_factory=_no_point)
    face_height: float = float("nan")

    @property
    def has_face(self) -> bool:
        return bool(np.isfinite(self.head).all())


@dataclass(frozen=True)
class BodyPose:
    """One frame's estimated upper body.

    Attributes
    ----------
    time : float
        Seconds on the source's clock.
    joints : ndarray (len(JOINTS), 3)
        Canonical frame, camera at the origin, metres; NaN rows for joints not estimated.
        Never invented: with no person in view every row is NaN and ``tracked`` is False.
    pixels : ndarray (len(JOINTS), 2)
        The same joints in the image, for overlays (NaN where unknown).
    tracked : bool
        Whether a person is being tracked in this frame.
    state : str
        A short word for overlays and logs (``"tracking"``, ``"no face"``, ``"lost"``...).
    """

    time: float
    joints: np.ndarray
    pixels: np.ndarray
    tracked: bool
    state: str = ""

    @classmethod
    def lost(cls, time: float, state: str = "lost") -> BodyPose:
        """A frame with nobody tracked: every joint NaN."""
        n = len(JOINTS)
        return cls(time, np.full((n, 3), np.nan), np.full((n, 2), np.nan), False, state)
