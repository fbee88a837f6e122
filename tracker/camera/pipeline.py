"""Frames to poses: a backend per frame, lost tracking made explicit, stage times kept.

A *backend* turns one image into a :class:`~tracker.body.BodyPose`:

* :class:`FrontEndBackend`: the image front end (:mod:`tracker.camera.front_end`) and a
  pose estimator behind it (:class:`~tracker.camera.estimator.PoseEstimator`: the thesis's
  filter or the flat stand-in). When the front end has lost the person the pose is
  :meth:`BodyPose.lost <tracker.body.BodyPose.lost>` and the estimator is reset.
* :class:`~tracker.camera.blazepose.BlazePoseBackend`: MediaPipe's model reads the image.

:func:`track_frames` runs a backend over a source's frames; a gap frame (no image: the
camera is gone) gives a lost pose and resets the backend, so a person is never carried
across a gap. Times per stage (seconds): ``decode`` (the source), then the backend's
(``face``, ``skin``, ``hands``, ``pose``).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ..body import BodyPose, CameraIntrinsics
from .estimator import PoseEstimator
from .front_end import FrontEnd, FrontEndResult
from .sources import Frame

DEFAULT_FOV = float(np.degrees(2 * np.arctan(320 / 525)))
"""Degrees across the image's longer side: the thesis's Kinect-like camera (f = 525 px at
640x480, 62.7 degrees), about a laptop webcam's."""


def intrinsics_for(
    width: int, height: int, focal: float | None = None, fov: float | None = None
) -> CameraIntrinsics:
    """The camera of a ``width`` x ``height`` image, with square pixels and the principal
    point at the centre: focal length ``focal`` pixels if given, else from ``fov``, the
    field of view in degrees across the longer side (default :data:`DEFAULT_FOV`).

    Square pixels whatever the aspect ratio: a 720x1280 phone video gets fx = fy (scaling
    the 640x480 camera to it gave fx 591, fy 1400, a person squashed to half their depth).
    """
    if focal is None:
        angle = DEFAULT_FOV if fov is None else float(fov)
        if not (np.isfinite(angle) and 1.0 <= angle <= 170.0):
            raise ValueError(f"field of view must be 1-170 degrees, got {fov}")
        focal = max(width, height) / 2 / np.tan(np.radians(angle) / 2)
    if not (np.isfinite(focal) and focal > 0):
        raise ValueError(f"focal length must be a positive number of pixels, got {focal}")
    focal = float(focal)
    return CameraIntrinsics(focal, focal, (width - 1) / 2, (height - 1) / 2, width, height)


@dataclass(frozen=True)
class TrackedFrame:
    """One source frame through a backend."""

    frame: Frame
    pose: BodyPose
    front: FrontEndResult | None = None
    timings: dict[str, float] = field(default_factory=dict)


class Backend(Protocol):
    """Image in, pose out (see the module docstring)."""

    name: str

    def process(
        self, image: np.ndarray, time: float
    ) -> tuple[BodyPose, FrontEndResult | None, dict[str, float]]: ...

    def reset(self) -> None: ...

    def close(self) -> None: ...


class FrontEndBackend:
    """The thesis front end with a pose estimator behind it.

    Parameters
    ----------
    name : str
    make_estimator : callable
        ``make_estimator(intrinsics) -> PoseEstimator``, called at the first frame (when
        the image size, hence the camera, is known).
    front_end : FrontEnd, optional
    focal, fov : float, optional
        Focal length in pixels, or field of view in degrees (:func:`intrinsics_for`).
    """

    def __init__(
        self,
        name: str,
        make_estimator: Callable[[CameraIntrinsics], PoseEstimator],
        front_end: FrontEnd | None = None,
        focal: float | None = None,
        fov: float | None = None,
    ) -> None:
        self.name = name
        self.make_estimator = make_estimator
        self.front_end = front_end if front_end is not None else FrontEnd()
        self.focal, self.fov = focal, fov
        self.estimator: PoseEstimator | None = None
        self.intrinsics: CameraIntrinsics | None = None

    def process(
        self, image: np.ndarray, time: float
    ) -> tuple[BodyPose, FrontEndResult | None, dict[str, float]]:
        height, width = image.shape[:2]
        if self.intrinsics is None or (self.intrinsics.width, self.intrinsics.height) != (
            width,
            height,
        ):
            self.intrinsics = intrinsics_for(width, height, self.focal, self.fov)
            self.estimator = self.make_estimator(self.intrinsics)
        assert self.estimator is not None
        front = self.front_end.process(image, time)
        clock = self.front_end.clock
        started = clock()
        if front.lost:
            self.estimator.reset()
            pose = BodyPose.lost(time, "no face")
        else:
            pose = self.estimator.step(front.measurement)
        timings = dict(front.timings, pose=clock() - started)
        return pose, front, timings

    def reset(self) -> None:
        self.front_end.reset()
        if self.estimator is not None:
            self.estimator.reset()

    def close(self) -> None:
        pass


def track_frame(frame: Frame, backend: Backend) -> TrackedFrame:
    """One frame through ``backend``; a gap frame gives a lost pose and resets it."""
    if frame.image is None:
        backend.reset()
        return TrackedFrame(frame, BodyPose.lost(frame.stamp, frame.reason or "no frame"))
    pose, front, timings = backend.process(frame.image, frame.stamp)
    return TrackedFrame(frame, pose, front, {"decode": frame.decode_s, **timings})


def track_frames(frames: Iterable[Frame], backend: Backend) -> Iterator[TrackedFrame]:
    """:func:`track_frame` for each frame."""
    for frame in frames:
        yield track_frame(frame, backend)
