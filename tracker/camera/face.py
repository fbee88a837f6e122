"""The face: Haar detection near the last face, a constant-velocity Kalman filter on its box.

Model (method.md section 4, the thesis's front end):

* Detector: OpenCV's ``haarcascade_frontalface_alt``. Its boxes are square; a face is
  ``(u, v, s)``, the box centre and side in pixels.
* Search: while a face is tracked, only a region around the predicted box is searched
  (the box grown by ``roi_margin`` sides on every side, or by 3 standard deviations of the
  prediction if that is more), rescaled so the face is about ``roi_face_px`` pixels
  high, with sizes limited to ``size_range`` of the prediction. That costs well under a
  millisecond, against ~150 ms for a full 640x480 search at default settings (measured
  here). The full frame is searched only while no face is tracked, downscaled so that the
  smallest face wanted (``min_face`` px) is the cascade's 24 px window.
* Filter: :class:`~tracker.camera.kalman.ConstantVelocityKalman` on ``(u, v, s)``.
  A face found in the full frame is *tentative* until it is found again near its
  prediction in the next frame (one-off false detections on the background are common);
  a tracked face missed for up to ``coast_s`` seconds (a hand in front of it, a turned
  head) is *coasting*: predicted and searched for, but not measured; after that it is lost
  and the full frame is searched again.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum
from pathlib import Path

import cv2
import numpy as np

from .kalman import ConstantVelocityKalman

CASCADE = "haarcascade_frontalface_alt.xml"
_CASCADE_WINDOW = 24  # px: the smallest face the cascade is asked to find in a searched image
NECK_BELOW_FACE_TOP = 1.65  # face heights from the face box's top to the neck (thesis)


class FaceState(Enum):
    """What the face tracker knows in a frame."""

    SEARCHING = "searching"  # no face: the full frame is searched
    TENTATIVE = "tentative"  # found once, waiting for confirmation
    TRACKING = "tracking"  # found in this frame near its prediction
    COASTING = "coasting"  # tracked, missed in this frame, still predicted


@dataclass(frozen=True)
class FaceObservation:
    """The face in one frame.

    Attributes
    ----------
    state : FaceState
    box : ndarray (4,) or None
        ``(x, y, w, h)`` of the filtered face box (also while coasting: the prediction),
        None while searching.
    detection : ndarray (4,) or None
        The raw Haar box found in this frame, if any.
    search_region : ndarray (4,) or None
        The ``(x, y, w, h)`` region searched in this frame (None: the full frame).
    """

    state: FaceState
    box: np.ndarray | None
    detection: np.ndarray | None
    search_region: np.ndarray | None

    @property
    def measured(self) -> bool:
        """A confirmed face was detected in this frame."""
        return self.state is FaceState.TRACKING

    @property
    def centre(self) -> np.ndarray:
        """The head measurement: the face box centre ``(u, v)`` (NaN without a box)."""
        if self.box is None:
            return np.full(2, np.nan)
        x, y, w, h = self.box
        return np.array([x + w / 2, y + h / 2])

    @property
    def neck(self) -> np.ndarray:
        """The neck: below the face centre, ``NECK_BELOW_FACE_TOP`` face heights under its top."""
        if self.box is None:
            return np.full(2, np.nan)
        x, y, w, h = self.box
        return np.array([x + w / 2, y + NECK_BELOW_FACE_TOP * h])


def load_cascade(name: str = CASCADE) -> cv2.CascadeClassifier:
    """The Haar cascade bundled with opencv-python(-headless) 4.x; a clear error otherwise."""
    folder = getattr(getattr(cv2, "data", None), "haarcascades", "")
    path = Path(folder) / name
    if not hasattr(cv2, "CascadeClassifier") or not path.is_file():
        raise RuntimeError(
            f"OpenCV {cv2.__version__} has no {name} (5.x dropped the Haar cascades): install "
            "the tracker extra, pip install 'opencv-python-headless>=4.10,<5'"
        )
    cascade = cv2.CascadeClassifier(str(path))
    if cascade.empty():
        raise RuntimeError(f"could not load the Haar cascade {path}")
    return cascade


class FaceDetector:
    """Haar face detection in the full frame or near a predicted face.

    Parameters
    ----------
    min_face : float
        Smallest face searched for in the full frame, pixels of the input image.
    roi_face_px : float
        Side a tracked face is rescaled to for the search near it.
    roi_margin : float
        The region searched around a predicted box, in box sides on every side.
    size_range : (float, float)
        Face sizes searched near a prediction, as fractions of the predicted size.
    scale_factor, min_neighbors : float, int
        ``detectMultiScale``'s pyramid step and the detections a face needs in the full frame.
    roi_min_neighbors : int
        The detections a face needs near its prediction (fewer: a false face next to a
        tracked one is unlikely, and a turned face gives fewer detections).

    The defaults were chosen on the tuning clips of ``intel_asl_gestures`` (the woman's
    and the grey T-shirt's: 95% of frames with a face measured at ~2 ms per search near
    the face); ``docs/tracker.md`` gives the held-out clips' numbers.
    """

    def __init__(
        self,
        min_face: float = 36.0,
        roi_face_px: float = 48.0,
        roi_margin: float = 0.4,
        size_range: tuple[float, float] = (0.8, 1.25),
        scale_factor: float = 1.1,
        min_neighbors: int = 3,
        roi_min_neighbors: int = 2,
    ) -> None:
        self.size_range = (float(size_range[0]), float(size_range[1]))
        self.roi_min_neighbors = int(roi_min_neighbors)
        self.min_face = float(min_face)
        self.roi_face_px = float(roi_face_px)
        self.roi_margin = float(roi_margin)
        self.scale_factor = float(scale_factor)
        self.min_neighbors = int(min_neighbors)
        self._cascade = load_cascade()

    def detect_full(self, gray: np.ndarray) -> np.ndarray:
        """Every face in ``gray`` as rows ``(x, y, w, h)`` in its pixels (largest first)."""
        scale = _CASCADE_WINDOW / self.min_face
        return self._detect(gray, scale, _CASCADE_WINDOW, None, (0.0, 0.0), self.min_neighbors)

    def detect_near(
        self, gray: np.ndarray, box: np.ndarray, spread: float = 0.0
    ) -> tuple[np.ndarray, np.ndarray]:
        """Faces near the predicted ``box`` ``(x, y, w, h)``; and the region searched.

        ``spread`` (pixels) widens the region, e.g. with the prediction's uncertainty.
        """
        x, y, w, h = (float(c) for c in box)
        side = max(w, h)
        margin = max(self.roi_margin * side, spread)
        height, width = gray.shape[:2]
        x0, y0 = max(int(x - margin), 0), max(int(y - margin), 0)
        x1, y1 = min(int(np.ceil(x + w + margin)), width), min(int(np.ceil(y + h + margin)), height)
        region = np.array([x0, y0, x1 - x0, y1 - y0], float)
        if x1 - x0 < 8 or y1 - y0 < 8:
            return np.zeros((0, 4)), region
        scale = min(self.roi_face_px / side, 3.0)
        target = side * scale
        faces = self._detect(
            gray[y0:y1, x0:x1],
            scale,
            max(int(self.size_range[0] * target), 20),
            int(np.ceil(self.size_range[1] * target)),
            (x0, y0),
            self.roi_min_neighbors,
        )
        return faces, region

    def _detect(self, image, scale, min_size, max_size, offset, min_neighbors) -> np.ndarray:
        if scale != 1.0:
            interpolation = cv2.INTER_AREA if scale < 1.0 else cv2.INTER_LINEAR
            image = cv2.resize(image, None, fx=scale, fy=scale, interpolation=interpolation)
        largest = (0, 0) if max_size is None else (int(max_size), int(max_size))  # (0, 0): any
        found = self._cascade.detectMultiScale(
            image,
            scaleFactor=self.scale_factor,
            minNeighbors=int(min_neighbors),
            minSize=(int(min_size), int(min_size)),
            maxSize=largest,
        )
        if len(found) == 0:
            return np.zeros((0, 4))
        boxes = np.asarray(found, float) / scale
        boxes[:, :2] += offset
        return boxes[np.argsort(-boxes[:, 2])]


class FaceTracker:
    """One person's face over time: detection near the prediction, Kalman filter on the box.

    Parameters
    ----------
    detector : FaceDetector
    coast_s : float
        How long a tracked face may go undetected before it is lost.
    q : float
        Acceleration noise of the box centre (px^2/s^3); its size gets a tenth of it.
    r : float
        Variance of a Haar box's centre (px^2); its size gets the same.
    """

    def __init__(
        self,
        detector: FaceDetector | None = None,
        coast_s: float = 0.5,
        q: float = 2.0e5,
        r: float = 9.0,
    ) -> None:
        self.detector = detector if detector is not None else FaceDetector()
        self.coast_s = float(coast_s)
        self.q, self.r = float(q), float(r)
        self.reset()

    def reset(self) -> None:
        """Forget the face: the next frame searches the full image."""
        self._filter: ConstantVelocityKalman | None = None
        self._confirmed = False
        self._last_time = -np.inf
        self._last_seen = -np.inf

    def _new_filter(self, box: np.ndarray) -> ConstantVelocityKalman:
        kalman = ConstantVelocityKalman(
            3,
            q=[self.q, self.q, self.q / 10],
            r=self.r,
            initial_speed_std=[200.0, 200.0, 50.0],
        )
        kalman.initialise(_box_to_state(box))
        return kalman

    def update(self, gray: np.ndarray, time: float) -> FaceObservation:
        """Track the face into the grey frame ``gray`` taken at ``time`` (seconds)."""
        kalman = self._filter
        if kalman is None:
            faces = self.detector.detect_full(gray)
            self._last_time = time
            if len(faces) == 0:
                return FaceObservation(FaceState.SEARCHING, None, None, None)
            self._filter, self._confirmed, self._last_seen = self._new_filter(faces[0]), False, time
            return FaceObservation(FaceState.TENTATIVE, faces[0].copy(), faces[0], None)

        predicted = kalman.predict(time - self._last_time)
        self._last_time = time
        spread = 3.0 * float(kalman.position_std[:2].max())
        faces, region = self.detector.detect_near(gray, _state_to_box(predicted), spread)
        match = _nearest(faces, predicted)
        if match is not None:
            kalman.update(_box_to_state(match))
            self._last_seen = time
            self._confirmed = True
            box = _state_to_box(kalman.position)
            return FaceObservation(FaceState.TRACKING, box, match, region)
        if not self._confirmed or time - self._last_seen > self.coast_s:
            self.reset()
            self._last_time = time
            return FaceObservation(FaceState.SEARCHING, None, None, region)
        return FaceObservation(FaceState.COASTING, _state_to_box(predicted), None, region)


def _box_to_state(box: np.ndarray) -> np.ndarray:
    x, y, w, h = box
    return np.array([x + w / 2, y + h / 2, (w + h) / 2])


def _state_to_box(state: np.ndarray) -> np.ndarray:
    u, v, s = state
    s = max(float(s), 1.0)
    return np.array([u - s / 2, v - s / 2, s, s])


def _nearest(faces: np.ndarray, predicted: np.ndarray) -> np.ndarray | None:
    """The detection whose centre is nearest the prediction, within one predicted side."""
    if len(faces) == 0:
        return None
    states = np.array([_box_to_state(f) for f in faces])
    distance = np.linalg.norm(states[:, :2] - predicted[:2], axis=1)
    best = int(np.argmin(distance))
    return faces[best] if distance[best] <= max(predicted[2], 1.0) else None
