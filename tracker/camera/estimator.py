"""The pose estimator interface: a measurement per frame in, a body pose out.

Any pose model behind the image front end implements :class:`PoseEstimator`: the thesis's
mixture-of-OU particle filter (:mod:`tracker.thesis`), or the flat stand-in
(:class:`~tracker.camera.flat_pose.FlatPoseEstimator`). The pipeline
(:mod:`tracker.camera.pipeline`) calls, per frame:

* ``step(measurement)`` while the front end tracks a person (the face is detected or
  coasting). Any field of the measurement may be NaN (a hand not found, the face missed
  for a frame while it coasts); the estimator returns a :class:`~tracker.body.BodyPose`
  for the measurement's time, with NaN for joints it cannot estimate;
* ``reset()`` when the front end has lost the person (no face for longer than it
  coasts): the pipeline then publishes :meth:`BodyPose.lost <tracker.body.BodyPose.lost>`
  itself, and the next ``step`` starts a new track.

An estimator is built by a factory ``make(intrinsics: CameraIntrinsics) -> PoseEstimator``
(:func:`tracker.camera.backends.estimator_factory` finds the thesis's one in
``tracker.thesis.make_estimator``).
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from ..body import BodyMeasurement, BodyPose


@runtime_checkable
class PoseEstimator(Protocol):
    """Turns one frame's :class:`BodyMeasurement` into a :class:`BodyPose`."""

    def step(self, measurement: BodyMeasurement) -> BodyPose:
        """The pose at ``measurement.time``."""
        ...

    def reset(self) -> None:
        """Forget the person: the next :meth:`step` starts a new track."""
        ...
