"""What a person sees of the tracker: a frame annotated with detections, skeleton and state.

Drawn (BGR): the face box (green when detected, yellow while coasting) and the region
searched near it (grey); skin blobs (magenta outlines) and their hand proposals (magenta
dots); the hands' predictions (cyan rings) and measurements (filled: subject's left
orange, right blue; a ring of the same colour: tracked but not said, "hand lost"); the
skeleton from the pose's pixels (white); a line of state text.
Line widths, dot sizes and the text are scaled to the frame (:func:`overlay_scale`: 1 at
480 px high), so a 1280x720 or a 4K frame is as readable as a webcam's.
:class:`OverlayWriter` writes the frames as a video (``--view FILE``); :func:`encode_view`
makes one a JPEG for the operator's console (``--publish-view HZ``, on
``pantomime/<user>/view``, :mod:`contract.keys`).
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from contract.keys import MAX_VIEW_BYTES
from recogniser.joints import JOINTS

from ..body import BodyPose
from .face import FaceState
from .front_end import FrontEndResult

BONES = (
    ("head", "neck"),
    ("neck", "shoulder_left"),
    ("neck", "shoulder_right"),
    ("shoulder_left", "elbow_left"),
    ("shoulder_right", "elbow_right"),
    ("elbow_left", "wrist_left"),
    ("elbow_right", "wrist_right"),
    ("wrist_left", "hand_left"),
    ("wrist_right", "hand_right"),
    ("neck", "torso"),
)
_INDEX = {name: i for i, name in enumerate(JOINTS)}
_LEFT, _RIGHT = (0, 140, 255), (255, 120, 0)
_MAGENTA, _CYAN, _WHITE = (255, 0, 255), (255, 255, 0), (255, 255, 255)


def _pt(p) -> tuple[int, int]:
    return round(float(p[0])), round(float(p[1]))


def _finite(p) -> bool:
    return p is not None and bool(np.isfinite(p).all())


def overlay_scale(image: np.ndarray) -> float:
    """How much bigger than on a 640x480 frame lines and text are drawn: the shorter side
    over 480 (a 1280x720 frame: 1.5; a 320x240 one: 0.5, never thinner than 1 px)."""
    return min(image.shape[:2]) / 480.0


def draw_overlay(
    image: np.ndarray, pose: BodyPose, front: FrontEndResult | None = None, text: str = ""
) -> np.ndarray:
    """A copy of ``image`` with the front end's detections and the pose drawn on it."""
    canvas = image.copy()
    scale = overlay_scale(image)

    def width(pixels: float) -> int:
        return max(1, round(pixels * scale))

    if front is not None:
        face = front.face
        if face.search_region is not None:
            x, y, w, h = face.search_region
            cv2.rectangle(canvas, _pt((x, y)), _pt((x + w, y + h)), (128, 128, 128), width(1))
        if face.box is not None:
            colour = (0, 220, 0) if face.state is FaceState.TRACKING else (0, 220, 220)
            x, y, w, h = face.box
            cv2.rectangle(canvas, _pt((x, y)), _pt((x + w, y + h)), colour, width(2))
        for blob in front.blobs:
            x, y, w, h = blob.box
            cv2.rectangle(canvas, _pt((x, y)), _pt((x + w, y + h)), _MAGENTA, width(1))
            for p in blob.proposals:
                cv2.circle(canvas, _pt(p), width(3), _MAGENTA, -1)
        if front.hands is not None:
            radius = int(0.3 * face.box[3]) if face.box is not None else width(10)
            m = front.measurement
            for predicted, tracked, said, colour in (
                (front.hands.predicted_left, front.hands.left, m.hand_left, _LEFT),
                (front.hands.predicted_right, front.hands.right, m.hand_right, _RIGHT),
            ):
                if _finite(predicted):
                    cv2.circle(canvas, _pt(predicted), radius, _CYAN, width(1))
                if _finite(said):  # measured and said: a filled dot
                    cv2.circle(canvas, _pt(said), width(6), colour, -1)
                elif _finite(tracked):  # tracked but not said ("hand lost"): a ring
                    cv2.circle(canvas, _pt(tracked), width(6), colour, width(1))
    for a, b in BONES:
        pa, pb = pose.pixels[_INDEX[a]], pose.pixels[_INDEX[b]]
        if _finite(pa) and _finite(pb):
            cv2.line(canvas, _pt(pa), _pt(pb), _WHITE, width(2))
    for name in JOINTS:
        p = pose.pixels[_INDEX[name]]
        if _finite(p):
            side = name.rsplit("_", 1)[-1]
            colour = {"left": _LEFT, "right": _RIGHT}.get(side, _WHITE)
            cv2.circle(canvas, _pt(p), width(4), colour, -1)
    label = f"t={pose.time:6.2f}s {pose.state or ('tracking' if pose.tracked else 'lost')}"
    if text:
        label += f"  {text}"
    font = max(0.4, 0.55 * scale)
    origin = (width(8), max(14, round(20 * scale)))
    cv2.putText(canvas, label, origin, cv2.FONT_HERSHEY_SIMPLEX, font, (0, 0, 0), width(3))
    cv2.putText(canvas, label, origin, cv2.FONT_HERSHEY_SIMPLEX, font, _WHITE, width(1))
    return canvas


VIEW_WIDTH = 640  # the console shows the frame at most this wide
VIEW_QUALITY = 75  # a 640x480 annotated frame is then ~40 kB


def encode_view(frame: np.ndarray, width: int = VIEW_WIDTH, quality: int = VIEW_QUALITY) -> bytes:
    """An annotated frame as a JPEG for the console: at most ``width`` pixels wide.

    Raises ValueError if OpenCV cannot encode it or it exceeds
    :data:`contract.keys.MAX_VIEW_BYTES` (the service would drop it).
    """
    height, wide = frame.shape[:2]
    if wide > width:
        frame = cv2.resize(
            frame, (width, round(height * width / wide)), interpolation=cv2.INTER_AREA
        )
    ok, jpeg = cv2.imencode(".jpg", frame, [cv2.IMWRITE_JPEG_QUALITY, quality])
    if not ok:
        raise ValueError(f"OpenCV could not encode a {frame.shape} frame as JPEG")
    if jpeg.size > MAX_VIEW_BYTES:
        raise ValueError(f"an annotated frame of {jpeg.size} bytes is over {MAX_VIEW_BYTES}")
    return jpeg.tobytes()


class OverlayWriter:
    """Annotated frames to a video file (``.mp4``: mp4v, ``.avi``: MJPG), opened lazily.

    Parameters
    ----------
    path : path
        The video to write; its folder is created.
    fps : float
        Frame rate stored in the file (the source's).
    """

    def __init__(self, path: str | Path, fps: float) -> None:
        self.path = Path(path)
        self.fps = float(fps) if fps and np.isfinite(fps) and fps > 0 else 30.0
        self._writer: cv2.VideoWriter | None = None
        self.frames = 0

    def write(self, frame: np.ndarray) -> None:
        if self._writer is None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            codec = "MJPG" if self.path.suffix.lower() == ".avi" else "mp4v"
            height, width = frame.shape[:2]
            fourcc = cv2.VideoWriter.fourcc(*codec)
            self._writer = cv2.VideoWriter(str(self.path), fourcc, self.fps, (width, height))
            if not self._writer.isOpened():
                raise OSError(f"cannot write a video to {self.path} (use .mp4 or .avi)")
        self._writer.write(frame)
        self.frames += 1

    def close(self) -> None:
        if self._writer is not None:
            self._writer.release()
            self._writer = None

    def __enter__(self) -> OverlayWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
