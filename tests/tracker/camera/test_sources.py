"""A live source drops stale frames rather than block; a replay delivers every frame.

There is no camera on this machine, so a *camera* here is a real video file read at a
camera's pace by :class:`ClipCamera` (a capture object like ``cv2.VideoCapture``'s): the
frames are real, only the device is stood in for.
"""

from __future__ import annotations

import itertools
import threading
import time

import numpy as np
import pytest

from tracker.camera.flat_pose import FlatPoseEstimator
from tracker.camera.pipeline import FrontEndBackend, track_frame
from tracker.camera.sources import CameraSource, VideoSource

cv2 = pytest.importorskip("cv2")


class ClipCamera:
    """A video file played as a camera at ``fps``; it stops delivering after ``fail_after``
    frames (unplugged), as ``cv2.VideoCapture.read`` does, by returning ``(False, None)``."""

    def __init__(self, frames, fps: float, fail_after: int | None = None, opened: bool = True):
        self.frames, self.period, self.fail_after = frames, 1.0 / fps, fail_after
        self.opened, self.read_count, self.next_time = opened, 0, time.monotonic()

    def isOpened(self) -> bool:
        return self.opened

    def read(self):
        if self.fail_after is not None and self.read_count >= self.fail_after:
            return False, None
        delay = self.next_time - time.monotonic()
        if delay > 0:
            time.sleep(delay)  # the camera's own frame clock
        self.next_time = max(self.next_time + self.period, time.monotonic())
        frame = self.frames[self.read_count % len(self.frames)]
        self.read_count += 1
        return True, frame

    def release(self) -> None:
        self.opened = False


def test_a_tracker_slower_than_the_camera_gets_the_newest_frames(asl_clip) -> None:
    """A 200 fps camera and the real front end (several ms a frame): frames are dropped,
    those tracked are in order and recent, and the camera is never made to wait."""
    _, frames = asl_clip("yes")
    camera = CameraSource(lambda: ClipCamera(frames, fps=200.0))
    backend = FrontEndBackend("flat", FlatPoseEstimator)
    tracked = []
    for frame in camera.frames():
        tracked.append(track_frame(frame, backend))
        if len(tracked) == 30:
            break
    camera.close()
    indices = [t.frame.index for t in tracked]
    assert camera.dropped > 0 and camera.grabbed > len(tracked)
    assert camera.delivered == len(tracked)
    assert indices == sorted(indices) and len(set(np.diff(indices))) > 1  # frames skipped
    assert all(t.frame.image is not None for t in tracked)
    stamps = [t.frame.stamp for t in tracked]
    assert all(b > a for a, b in itertools.pairwise(stamps))


def test_a_replay_delivers_every_frame_in_order_at_the_tracker_s_pace(asl_clip) -> None:
    path, frames = asl_clip("yes")
    source = VideoSource(path)
    backend = FrontEndBackend("flat", FlatPoseEstimator)
    indices = []
    for frame in source.frames():
        track_frame(frame, backend)
        indices.append(frame.index)
    assert indices == list(range(len(frames)))
    assert source.fps == pytest.approx(30.0)


def test_a_camera_that_disappears_gives_gaps_then_frames_again(asl_clip) -> None:
    _, frames = asl_clip("yes")
    opened = []

    def open_capture() -> ClipCamera:
        # The first camera dies after 10 frames; reopening it works.
        opened.append(ClipCamera(frames, fps=60.0, fail_after=10 if not opened else None))
        return opened[-1]

    camera = CameraSource(open_capture, frame_timeout=0.05, reopen_s=0.3)
    kinds: list[str] = []
    for frame in camera.frames():
        kinds.append("frame" if frame.image is not None else frame.reason)
        if (kinds[-1] == "frame" and len(set(kinds)) > 1) or len(kinds) > 500:
            break  # frames again after a gap (or something is wrong)
    camera.close()
    assert kinds[0] == "frame"
    gaps = [k for k in kinds if k != "frame"]
    assert gaps and len(opened) == 2 and camera.failures == 1
    assert kinds[-1] == "frame"  # delivering again after the reopen


def test_no_camera_at_all_yields_gap_frames_and_keeps_trying() -> None:
    attempts = threading.Semaphore(0)

    def open_capture() -> ClipCamera:
        attempts.release()
        return ClipCamera([], fps=30.0, opened=False)

    camera = CameraSource(open_capture, frame_timeout=0.05, reopen_s=0.05)
    gaps = []
    for frame in camera.frames():
        gaps.append(frame)
        if len(gaps) == 3:
            break
    assert attempts.acquire(timeout=5.0) and attempts.acquire(timeout=5.0)  # retried
    camera.close()
    assert all(f.image is None and f.reason == "no camera" for f in gaps)
    assert camera.grabbed == 0
