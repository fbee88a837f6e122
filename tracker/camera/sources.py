"""Where frames come from: a camera, a video file or a folder of images, on the source's clock.

* :class:`VideoSource` and :class:`ImageFolderSource` are **replays**: every frame is
  delivered (lossless), stamped ``index / fps``. Their pace is set by whoever consumes
  them (:class:`tracker.publish.FramePacer`: real time, faster, or as fast as possible).
* :class:`CameraSource` is **live**: a grabber thread reads the camera as fast as it
  delivers and keeps only the newest frame, so a consumer that falls behind gets the
  latest picture (the others are counted in ``dropped``) instead of an ever older queue.
  Frames are stamped with the monotonic clock at grab. No camera, or a camera that stops
  delivering (unplugged, in use): the source yields *gap* frames (``image is None``, with
  the reason) every ``frame_timeout`` seconds and keeps trying to reopen it every
  ``reopen_s``; it never raises mid-stream.

Each :class:`Frame` carries the seconds its decoding took (``decode_s``), for the benchmark.
"""

from __future__ import annotations

import re
import sys
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import cv2
import numpy as np

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp")


@dataclass(frozen=True)
class Frame:
    """One picture from a source, or a gap where none came.

    Attributes
    ----------
    stamp : float
        Seconds on the source's clock.
    image : ndarray (H, W, 3) uint8 BGR, or None
        None for a gap: no frame arrived (``reason`` says why).
    index : int
        The frame's number in the source (-1 for a gap).
    decode_s : float
        Seconds spent reading and decoding it.
    reason : str
    """

    stamp: float
    image: np.ndarray | None
    index: int
    decode_s: float = 0.0
    reason: str = ""


class FrameSource(Protocol):
    """What the tracker reads frames from."""

    live: bool
    fps: float

    def frames(self) -> Iterator[Frame]: ...

    def close(self) -> None: ...


class VideoSource:
    """Every frame of a video file, stamped ``index / fps`` (lossless replay).

    ``clock`` times the decoding (wall time by default; ``time.thread_time`` for CPU time).
    """

    live = False

    def __init__(self, path: str | Path, clock: Callable[[], float] = time.perf_counter) -> None:
        self.clock = clock
        self.path = Path(path)
        if not self.path.is_file():
            raise FileNotFoundError(f"no video file {self.path}")
        capture = cv2.VideoCapture(str(self.path))
        if not capture.isOpened():
            raise ValueError(f"OpenCV cannot read {self.path} as a video")
        fps = float(capture.get(cv2.CAP_PROP_FPS))
        self.fps = fps if np.isfinite(fps) and 1.0 <= fps <= 1000.0 else 30.0
        self._capture = capture

    def frames(self) -> Iterator[Frame]:
        index = 0
        while True:
            started = self.clock()
            ok, image = self._capture.read()
            if not ok:
                return
            yield Frame(index / self.fps, image, index, self.clock() - started)
            index += 1

    def close(self) -> None:
        self._capture.release()


def _natural_key(path: Path) -> list:
    return [int(t) if t.isdigit() else t.lower() for t in re.split(r"(\d+)", path.name)]


class ImageFolderSource:
    """The images of a folder in natural name order (``frame2`` before ``frame10``),
    stamped ``index / fps``. An unreadable image is reported on stderr and skipped (its
    time slot stays empty, as a dropped frame would)."""

    live = False

    def __init__(self, folder: str | Path, fps: float = 30.0) -> None:
        self.folder = Path(folder)
        if not self.folder.is_dir():
            raise FileNotFoundError(f"no image folder {self.folder}")
        if not (np.isfinite(fps) and fps > 0):
            raise ValueError(f"fps must be a positive number, got {fps}")
        self.fps = float(fps)
        self.files = sorted(
            (p for p in self.folder.iterdir() if p.suffix.lower() in IMAGE_SUFFIXES),
            key=_natural_key,
        )
        if not self.files:
            raise ValueError(f"{self.folder} holds no images ({', '.join(IMAGE_SUFFIXES)})")
        self.skipped: list[Path] = []

    def frames(self) -> Iterator[Frame]:
        for index, path in enumerate(self.files):
            started = time.perf_counter()
            image = cv2.imread(str(path), cv2.IMREAD_COLOR)
            if image is None:
                self.skipped.append(path)
                print(f"skipping {path}: not a readable image", file=sys.stderr)
                continue
            yield Frame(index / self.fps, image, index, time.perf_counter() - started)

    def close(self) -> None:
        pass


class Capture(Protocol):
    """The part of ``cv2.VideoCapture`` a camera source uses."""

    def isOpened(self) -> bool: ...

    def read(self) -> tuple[bool, np.ndarray | None]: ...

    def release(self) -> None: ...


def open_camera(index: int, width: int = 640, height: int = 480) -> Capture:
    """OpenCV camera ``index`` asking for ``width`` x ``height`` and a one-frame buffer."""
    capture = cv2.VideoCapture(index)
    if capture.isOpened():
        capture.set(cv2.CAP_PROP_FRAME_WIDTH, width)
        capture.set(cv2.CAP_PROP_FRAME_HEIGHT, height)
        capture.set(cv2.CAP_PROP_BUFFERSIZE, 1)
    return capture


class CameraSource:
    """A live camera: newest frame only, gaps when it delivers nothing (see module doc).

    Parameters
    ----------
    open_capture : callable
        Returns an opened (or failed) capture, e.g. ``lambda: open_camera(0)``; called
        again to reopen after a failure.
    fps : float
        The camera's nominal frame rate (for the overlay video's header only).
    frame_timeout : float
        Seconds without a frame before a gap frame is yielded.
    reopen_s : float
        Seconds between attempts to reopen a failed camera.
    clock : callable
        The clock frames are stamped with.
    """

    live = True

    def __init__(
        self,
        open_capture: Callable[[], Capture],
        fps: float = 30.0,
        frame_timeout: float = 0.5,
        reopen_s: float = 1.0,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.open_capture = open_capture
        self.fps = float(fps)
        self.frame_timeout = float(frame_timeout)
        self.reopen_s = float(reopen_s)
        self.clock = clock
        self.grabbed = 0  # frames read from the camera
        self.delivered = 0  # frames handed to the consumer
        self.dropped = 0  # frames replaced by a newer one before the consumer took them
        self.failures = 0  # times the camera could not be opened or stopped delivering
        self.connected = False
        self._latest: Frame | None = None
        self._condition = threading.Condition()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def _grab(self) -> None:
        capture: Capture | None = None
        index = 0
        while not self._stop.is_set():
            if capture is None:
                capture = self.open_capture()
                if not capture.isOpened():
                    capture.release()
                    capture = None
                    self.connected = False
                    self.failures += 1
                    self._stop.wait(self.reopen_s)
                    continue
                self.connected = True
            started = time.perf_counter()
            ok, image = capture.read()
            if not ok or image is None:
                capture.release()
                capture = None
                self.connected = False
                self.failures += 1
                self._stop.wait(self.reopen_s)
                continue
            frame = Frame(self.clock(), image, index, time.perf_counter() - started)
            index += 1
            with self._condition:
                self.grabbed += 1
                if self._latest is not None:
                    self.dropped += 1
                self._latest = frame
                self._condition.notify()
        if capture is not None:
            capture.release()
        self.connected = False

    def start(self) -> None:
        if self._thread is None:
            self._thread = threading.Thread(target=self._grab, name="camera-grabber", daemon=True)
            self._thread.start()

    def frames(self) -> Iterator[Frame]:
        """The newest frame each time one is asked for; a gap frame after a silence."""
        self.start()
        while not self._stop.is_set():
            with self._condition:
                self._condition.wait_for(
                    lambda: self._latest is not None or self._stop.is_set(), self.frame_timeout
                )
                frame, self._latest = self._latest, None
            if frame is None:
                if self._stop.is_set():
                    return
                reason = "camera not delivering" if self.connected else "no camera"
                yield Frame(self.clock(), None, -1, reason=reason)
                continue
            self.delivered += 1
            yield frame

    def close(self) -> None:
        self._stop.set()
        with self._condition:
            self._condition.notify_all()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
