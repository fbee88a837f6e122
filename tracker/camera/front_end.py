"""The image front end: a BGR frame in, a :class:`~tracker.body.BodyMeasurement` out.

Stages per frame (seed figure 1.1; each is its own module):

1. **face** (:mod:`.face`): the grey frame at full resolution, searched near the last face
   (the full frame only while no face is tracked); head = the face box centre, neck =
   (face centre x, face top + 1.65 face heights).
2. **skin** (:mod:`.skin`, :mod:`.foreground`): the frame downscaled to ``work_width``
   pixels wide (320 for 640x480: skin needs no more, and it quarters the cost), MOG2
   foreground at half that again, Lab conversion, the skin model updated from the face box and
   back-projected, weighted by the foreground; the face and the neck below it are masked out.
3. **hands** (:mod:`.hands`): skin blobs, their proposals, the left/right assignment.

Measurements are what was measured in this frame: ``head``/``neck``/``face_height`` are
NaN when the face was not detected (also while it coasts), the hands NaN when no proposal
was assigned or the hand taken is not vouched for (:meth:`FrontEnd._confident`: still,
across the body, too small, a moving camera): "hand lost", never a wrong hand.
:attr:`FrontEndResult.lost` says when nobody is tracked at all (no face for longer than the
face tracker's ``coast_s``): the pipeline then reports
:meth:`BodyPose.lost <tracker.body.BodyPose.lost>`. Stage times (seconds) are returned with
each result, for the benchmark and the overlay.
"""

from __future__ import annotations

import time as _time
from collections.abc import Callable
from dataclasses import dataclass, field

import cv2
import numpy as np

from ..body import BodyMeasurement
from .face import NECK_BELOW_FACE_TOP, FaceObservation, FaceState, FaceTracker
from .foreground import Foreground
from .hands import HandAssignment, HandTracker, SkinBlob, find_blobs
from .skin import SkinModel
from .static_skin import StaticSkin

# The masked region around the face: the box grown by this fraction sideways and upwards,
# and down to the neck (hair and the throat are skin-coloured but are not hands).
_FACE_MASK_MARGIN = 0.15


@dataclass(frozen=True)
class FrontEndResult:
    """One frame through the front end.

    Attributes
    ----------
    measurement : BodyMeasurement
    face : FaceObservation
    blobs : list of SkinBlob
        In full-resolution pixels.
    hands : HandAssignment or None
    timings : dict
        Seconds spent in ``face``, ``skin`` and ``hands``.
    """

    measurement: BodyMeasurement
    face: FaceObservation
    blobs: list[SkinBlob] = field(default_factory=list)
    hands: HandAssignment | None = None
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def lost(self) -> bool:
        """Nobody is tracked: no face, not even one coasting."""
        return self.face.state in (FaceState.SEARCHING, FaceState.TENTATIVE)


class FrontEnd:
    """Face, skin and hands: the thesis tracker's image front end.

    Parameters
    ----------
    face : FaceTracker, optional
    skin : SkinModel, optional
    foreground : Foreground, optional
    hands : HandTracker, optional
    work_width : int
        Width (pixels) the frame is downscaled to for skin and blobs.
    foreground_width : int
        Width the foreground is computed at (MOG2 costs 2 ms at 320x240, 0.5 at 160x120;
        "is this pixel moving" needs no finer answer), then scaled up to ``work_width``.
    skin_threshold : int
        Weighted skin likelihood (0..255) a blob pixel needs (:func:`.hands.find_blobs`).
    clock : callable
        The clock stage times are read from: wall time by default (latency), or e.g.
        ``time.thread_time`` for CPU time on a shared machine (the benchmark).
    min_motion, max_across, min_area : float
        A tracked hand is said (measured) only with at least ``min_motion`` of the
        foreground around it, at most ``max_across`` face heights across the body's
        midline, on a blob of at least ``min_area`` face areas (:meth:`_confident`).
    max_foreground : float
        Share of the frame on the foreground above which the camera is taken to be moving
        and no hand is said.
    """

    def __init__(
        self,
        face: FaceTracker | None = None,
        skin: SkinModel | None = None,
        foreground: Foreground | None = None,
        hands: HandTracker | None = None,
        static: StaticSkin | None = None,
        work_width: int = 320,
        foreground_width: int = 160,
        skin_threshold: int = 90,
        clock: Callable[[], float] = _time.perf_counter,
        min_motion: float = 0.6,
        max_across: float = 0.25,
        min_area: float = 0.16,
        max_foreground: float = 0.4,
    ) -> None:
        self.max_foreground = float(max_foreground)
        self.clock = clock
        self.min_motion, self.max_across, self.min_area = min_motion, max_across, min_area
        self.face = face if face is not None else FaceTracker()
        self.skin = skin if skin is not None else SkinModel()
        self.foreground = foreground if foreground is not None else Foreground()
        self.hands = hands if hands is not None else HandTracker()
        self.static = static if static is not None else StaticSkin()
        self.work_width = int(work_width)
        self.foreground_width = int(foreground_width)
        self.skin_threshold = int(skin_threshold)
        self.last_likelihood: np.ndarray | None = None  # the weighted skin map, for overlays

    def reset(self) -> None:
        """Forget the person (the skin model is kept: it is most likely the same one)."""
        self.face.reset()
        self.hands.reset()
        self.foreground.reset()
        self.static.reset()

    def process(self, image: np.ndarray, time: float) -> FrontEndResult:
        """Measure the person in the BGR ``image`` taken at ``time`` (seconds)."""
        clock = self.clock
        started = clock()
        gray = cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
        face = self.face.update(gray, time)
        after_face = clock()

        scale = min(self.work_width / image.shape[1], 1.0)
        small = image
        if scale < 1.0:
            small = cv2.resize(image, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
        mask = self._foreground(small)  # every frame: the background keeps learning
        lost = face.state in (FaceState.SEARCHING, FaceState.TENTATIVE) or face.box is None
        timings = {"face": after_face - started}
        if lost:
            self.hands.reset()
            self.last_likelihood = None
            timings.update(skin=clock() - after_face, hands=0.0)
            return FrontEndResult(BodyMeasurement(time), face, timings=timings)

        box = np.asarray(face.box, float)
        lab = cv2.cvtColor(small, cv2.COLOR_BGR2Lab)
        if face.measured:
            self.skin.update(lab, box * scale)
        likelihood = self.foreground.weigh(self.skin.back_project(lab), mask)
        _mask_face(likelihood, box * scale)
        tracked = [p * scale for p in self.hands.tracked_points()]
        static = self.static.update(likelihood, mask, tracked, float(box[3]) * scale, time)
        likelihood[static > 0] = 0  # skin-coloured background is never a hand
        self.last_likelihood = likelihood
        after_skin = clock()

        face_height = float(box[3])
        blobs = find_blobs(likelihood, face_height * scale, mask, self.skin_threshold)
        blobs = [_rescale(b, 1.0 / scale) for b in blobs]
        proposals = np.zeros((0, 2), float)
        moving = motion = np.zeros(0)
        owner = np.zeros(0, int)
        if blobs:
            owner = np.concatenate([np.full(len(b.proposals), k) for k, b in enumerate(blobs)])
            proposals = np.concatenate([b.proposals for b in blobs])
            moving = np.concatenate([np.full(len(b.proposals), b.moving) for b in blobs])
            motion = np.concatenate([b.end_motion for b in blobs])  # type: ignore[misc]
        hands = self.hands.update(proposals, face.neck, face_height, time, moving, motion)
        timings.update(skin=after_skin - after_face, hands=clock() - after_skin)

        measured = face.measured
        nan2 = np.full(2, np.nan)
        # A camera that moves (handheld) puts the whole frame on the foreground: motion then
        # says nothing about hands, and skin-coloured background moves too. Hands lost.
        still_camera = float(np.count_nonzero(mask)) <= self.max_foreground * mask.size
        said = {
            hand: point
            if still_camera
            and self._confident(hand, hands, blobs, owner, motion, face.neck, face_height)
            else nan2
            for hand, point in (("left", hands.left), ("right", hands.right))
        }
        measurement = BodyMeasurement(
            time,
            head=face.centre if measured else nan2,
            neck=face.neck if measured else nan2.copy(),
            hand_left=said["left"],
            hand_right=said["right"],
            face_height=face_height if measured else float("nan"),
        )
        return FrontEndResult(measurement, face, blobs, hands, timings)

    def _confident(self, hand, hands, blobs, owner, motion, neck, face_height) -> bool:
        """Whether the proposal ``hand`` took is said as a measurement (else "hand lost").

        The hand is still tracked either way; what is said must be a hand: one that moves
        (the foreground around it: still skin is furniture, a print, an elbow), on its own
        side of the body, on a blob the size of a hand at least (the gates' values from the
        tuning clips, against BlazePose: docs/tracker.md).
        """
        index = hands.proposal.get(hand)
        if index is None:
            return False
        point = getattr(hands, hand)
        side = 1.0 if hand == "left" else -1.0
        blob = blobs[int(owner[index])]
        return bool(
            motion[index] >= self.min_motion
            and side * (point[0] - neck[0]) >= -self.max_across * face_height
            and blob.area >= self.min_area * face_height**2
        )

    def _foreground(self, small: np.ndarray) -> np.ndarray:
        factor = self.foreground_width / small.shape[1]
        if factor >= 1.0:
            return self.foreground.apply(small)
        tiny = cv2.resize(small, None, fx=factor, fy=factor, interpolation=cv2.INTER_AREA)
        mask = self.foreground.apply(tiny)
        size = (small.shape[1], small.shape[0])
        return cv2.resize(mask, size, interpolation=cv2.INTER_NEAREST)


def _mask_face(likelihood: np.ndarray, box: np.ndarray) -> None:
    """Zero the face, the hair around it and the neck below it, in place."""
    x, y, w, h = box
    margin = _FACE_MASK_MARGIN * w
    x0, y0 = int(max(x - margin, 0)), int(max(y - margin, 0))
    x1, y1 = int(x + w + margin), int(y + NECK_BELOW_FACE_TOP * h)
    likelihood[y0 : max(y1, y0), x0 : max(x1, x0)] = 0


def _rescale(blob: SkinBlob, factor: float) -> SkinBlob:
    """A blob found in the downscaled image, in full-resolution pixels (pixel centres)."""

    def point(p: np.ndarray) -> np.ndarray:
        return (p + 0.5) * factor - 0.5

    return SkinBlob(
        point(blob.centroid),
        blob.area * factor**2,
        blob.box * factor,
        point(blob.proposals),
        blob.moving,
        blob.end_motion,
    )
