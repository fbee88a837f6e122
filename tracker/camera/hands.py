"""Hand measurement proposals from skin blobs, and their assignment to the two hands.

Model (method.md section 4; the thesis gives the idea, the details are ours):

* **Blobs**: the weighted skin likelihood (face and neck masked out) is smoothed,
  thresholded, closed (gaps under ``join`` face heights) and split into connected
  components; components smaller than ``min_area`` face areas are noise, larger than
  ``max_area`` background.
* **Proposals**: a compact blob proposes its centroid. An elongated blob (a bare forearm,
  or two hands together) proposes its two *ends* instead: the centroid plus or minus 1.2
  standard deviations along its major axis (for a uniform bar, 1.73 reaches the tip; 1.2 is
  the middle of the last quarter, where a hand is). Only proposals within ``reach`` face
  heights of the neck are kept: farther skin is someone else, or a wall.
* **Assignment**: each hand has a constant-velocity Kalman filter in pixels. A tracked hand
  may take a proposal within ``gate`` face heights of its prediction, at a cost of the
  squared normalised distance; an untracked hand may take a proposal on its own side of the
  body (the subject's right hand is on the image's left), below the top of the face, from a
  blob that moves (at least ``min_moving`` of it on the foreground: a skin-coloured screen
  or wall never does),
  preferring ends far from the shoulder (a hanging or raised arm's hand is its far end).
  Every combination of (left, right) among the proposals (or none) is scored and the
  cheapest wins; the two hands never share a proposal, and crossing them over costs extra.
  A hand not assigned for ``hold_s`` seconds is untracked again.

All geometry is in face heights, so it holds for a person near or far from the camera.
Pure numpy apart from the blob labelling (OpenCV's connected components).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import cv2
import numpy as np

from .face import NECK_BELOW_FACE_TOP
from .kalman import ConstantVelocityKalman

# Face heights from the neck (face top + 1.65 face heights) to a shoulder, sideways and down:
# BlazePose's shoulders on the tuning clips, median 0.96 and 0.07 (10-90 %: 0.80-1.16 and
# -0.06-0.26). A hand is at most ARM_REACH face heights from its shoulder there (99 %: 3.76,
# the largest 3.90, an arm held straight).
SHOULDER_OFFSET = (1.0, 0.1)
ARM_REACH = 4.0


@dataclass(frozen=True)
class SkinBlob:
    """A connected skin region (pixels of the image it was found in)."""

    centroid: np.ndarray  # (2,)
    area: float
    box: np.ndarray  # (x, y, w, h)
    proposals: np.ndarray  # (1 or 2, 2): the points it proposes as hands
    moving: float = 1.0  # fraction of its pixels on the foreground
    end_motion: np.ndarray | None = None  # (1 or 2,): foreground fraction around each proposal


@dataclass(frozen=True)
class HandAssignment:
    """The hands in one frame: measured points (NaN: none) and what the tracker predicted."""

    left: np.ndarray
    right: np.ndarray
    predicted_left: np.ndarray = field(default_factory=lambda: np.full(2, np.nan))
    predicted_right: np.ndarray = field(default_factory=lambda: np.full(2, np.nan))
    proposal: dict[str, int] = field(default_factory=dict)  # hand -> index of the proposal taken


def find_blobs(
    likelihood: np.ndarray,
    face_height: float,
    foreground: np.ndarray | None = None,
    threshold: int = 90,
    min_area: float = 0.04,
    max_area: float = 4.0,
    elongation: float = 0.35,
    join: float = 0.1,
) -> list[SkinBlob]:
    """Skin blobs of a uint8 likelihood map, largest first.

    Parameters
    ----------
    likelihood : ndarray (H, W) uint8
        Weighted skin likelihood, face and neck already masked out.
    face_height : float
        Face height in the map's pixels: the unit of the size thresholds.
    foreground : ndarray (H, W) uint8, optional
        The foreground mask, to measure how much of each blob moves (:attr:`SkinBlob.moving`).
    threshold : int
        Likelihood (0..255) a smoothed pixel needs to be skin.
    min_area, max_area : float
        Smallest and largest blob, in face areas (``face_height ** 2``): smaller is noise,
        larger is a wall or a lamp (a hand is about half a face area, a bare forearm with
        its hand about two).
    elongation : float
        A blob whose major-axis standard deviation exceeds this many face heights proposes
        its two ends rather than its centroid.
    join : float
        Gaps narrower than this many face heights are closed (morphological closing) before
        labelling, so an arm broken by a sleeve edge or a shadow stays one blob.
    """
    smoothed = cv2.GaussianBlur(likelihood, (5, 5), 0)
    _, binary = cv2.threshold(smoothed, threshold, 255, cv2.THRESH_BINARY)
    radius = round(join * face_height / 2)
    if radius > 0:
        kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))
        binary = cv2.morphologyEx(binary, cv2.MORPH_CLOSE, kernel)
    count, labels, stats, centroids = cv2.connectedComponentsWithStats(binary, connectivity=8)
    smallest, largest = min_area * face_height**2, max_area * face_height**2
    moving = np.ones(count)
    if foreground is not None and count > 1:
        on = np.bincount(labels[foreground > 0], minlength=count)
        moving = on / np.maximum(stats[:, cv2.CC_STAT_AREA], 1)
    blobs = []
    for i in np.argsort(-stats[1:, cv2.CC_STAT_AREA]) + 1:
        area = float(stats[i, cv2.CC_STAT_AREA])
        if area < smallest:
            break
        if area > largest:
            continue
        x, y, w, h = (int(v) for v in stats[i, :4])
        centroid = centroids[i].astype(float)
        proposals = centroid[None]
        if max(w, h) > 2 * elongation * face_height:
            ys, xs = np.nonzero(labels[y : y + h, x : x + w] == i)
            points = np.column_stack([xs + x, ys + y]).astype(float)
            covariance = np.cov(points, rowvar=False)
            eigenvalues, eigenvectors = np.linalg.eigh(covariance)
            major_std = float(np.sqrt(max(eigenvalues[-1], 0.0)))
            if major_std > elongation * face_height:
                axis = eigenvectors[:, -1]
                proposals = np.array(
                    [centroid + 1.2 * major_std * axis, centroid - 1.2 * major_std * axis]
                )
        box = np.array([x, y, w, h], float)
        end_motion = np.full(len(proposals), float(moving[i]))
        if foreground is not None and len(proposals) == 2:
            end_motion = _motion_around(foreground, proposals, 0.4 * face_height)
        blobs.append(SkinBlob(centroid, area, box, proposals, float(moving[i]), end_motion))
    return blobs


def _motion_around(foreground: np.ndarray, points: np.ndarray, radius: float) -> np.ndarray:
    """The foreground fraction in a square of half-side ``radius`` around each point: a
    forearm's moving end is its hand (the elbow moves less)."""
    r = max(round(radius), 1)
    height, width = foreground.shape[:2]
    result = np.zeros(len(points))
    for k, (u, v) in enumerate(points):
        x, y = round(u), round(v)
        patch = foreground[
            max(y - r, 0) : min(y + r + 1, height), max(x - r, 0) : min(x + r + 1, width)
        ]
        result[k] = float((patch > 0).mean()) if patch.size else 0.0
    return result


class HandTracker:
    """Assigns skin-blob proposals to the subject's left and right hands over time.

    Parameters
    ----------
    gate : float
        Face heights a tracked hand may move from its prediction.
    reach : float
        Face heights from the neck beyond which no proposal is a hand.
    hold_s : float
        Seconds a hand stays tracked without a proposal.
    miss_cost : float
        Cost of leaving a hand unassigned (a tracked hand's proposal at the gate costs 1).
    cross_cost : float
        Extra cost of the right hand right of the left hand (in the image) by > 0.5 face.
    min_moving : float
        Fraction of a blob on the foreground for an untracked hand to start on it.
    arm_reach : float
        Face heights from a hand's own shoulder (:data:`SHOULDER_OFFSET`) beyond which a
        proposal is not that hand: an arm reaches no farther.
    motion_weight : float
        How much a moving proposal (foreground around it) is preferred over a still one:
        of a forearm's two ends, the hand is the one that moves.
    cross_limit : float
        Face heights a hand may be across the body's midline (the neck's u) on the other
        side: to the other shoulder (1.0) and a little beyond, never at the far end of the
        other arm (a hanging hand's track was taken by the other forearm's elbow end).
    pickup_side : float
        Face heights out from the midline, on its own side, where an untracked hand may be
        picked up: a hand in front of the chest's middle may be either (the other hand's
        track, with this hand out of view, took it), a hand at the side is that side's.
    """

    def __init__(
        self,
        gate: float = 1.5,
        reach: float = 4.5,
        hold_s: float = 0.3,
        miss_cost: float = 1.1,
        cross_cost: float = 0.6,
        min_moving: float = 0.1,
        arm_reach: float = ARM_REACH,
        motion_weight: float = 0.3,
        cross_limit: float = 1.5,
        pickup_side: float = 0.5,
    ) -> None:
        self.cross_limit, self.pickup_side = float(cross_limit), float(pickup_side)
        self.gate, self.reach, self.hold_s = float(gate), float(reach), float(hold_s)
        self.min_moving = float(min_moving)
        self.arm_reach, self.motion_weight = float(arm_reach), float(motion_weight)
        self.miss_cost, self.cross_cost = float(miss_cost), float(cross_cost)
        self.reset()

    def reset(self) -> None:
        self._filters: dict[str, ConstantVelocityKalman | None] = {"left": None, "right": None}
        self._last_seen = {"left": -np.inf, "right": -np.inf}
        self._last_time: float | None = None

    def tracked_points(self) -> list[np.ndarray]:
        """Where the tracked hands were last (their filters' positions)."""
        return [k.position.copy() for k in self._filters.values() if k is not None]

    def _new_filter(self, point: np.ndarray, face_height: float) -> ConstantVelocityKalman:
        # Noise scales with the face: a hand moves ~3 m/s^2 ≈ 20 face heights/s^2 at most.
        kalman = ConstantVelocityKalman(
            2,
            q=(30.0 * face_height) ** 2,
            r=(0.15 * face_height) ** 2,
            initial_speed_std=5.0 * face_height,
        )
        kalman.initialise(point)
        return kalman

    def update(
        self,
        proposals: np.ndarray,
        neck: np.ndarray,
        face_height: float,
        time: float,
        moving: np.ndarray | None = None,
        motion: np.ndarray | None = None,
    ) -> HandAssignment:
        """Assign ``proposals`` ``(P, 2)`` (pixels) given the neck and face height at ``time``;
        ``moving`` ``(P,)`` is the foreground fraction of each proposal's blob (default 1),
        ``motion`` ``(P,)`` the foreground fraction around each proposal (default 0)."""
        dt = 0.0 if self._last_time is None else time - self._last_time
        self._last_time = time
        predicted = {}
        for hand, kalman in self._filters.items():
            if kalman is not None and time - self._last_seen[hand] > self.hold_s:
                self._filters[hand] = kalman = None
            predicted[hand] = kalman.predict(dt) if kalman is not None else np.full(2, np.nan)

        proposals = np.asarray(proposals, float).reshape(-1, 2)
        moving = np.ones(len(proposals)) if moving is None else np.asarray(moving, float)
        motion = np.zeros(len(proposals)) if motion is None else np.asarray(motion, float)
        near = np.linalg.norm(proposals - neck, axis=1) <= self.reach * face_height
        proposals, moving, motion = proposals[near], moving[near], motion[near]
        cost = {
            hand: self._costs(hand, proposals, moving, neck, face_height)
            - self.motion_weight * motion
            for hand in ("left", "right")
        }
        best, choice = np.inf, (None, None)
        options = [None, *range(len(proposals))]
        for left, right in itertools.product(options, options):
            if left is not None and left == right:
                continue
            total = (self.miss_cost if left is None else cost["left"][left]) + (
                self.miss_cost if right is None else cost["right"][right]
            )
            if left is not None and right is not None:
                if proposals[right][0] > proposals[left][0] + 0.5 * face_height:
                    total += self.cross_cost
            if total < best:
                best, choice = total, (left, right)

        measured: dict[str, np.ndarray] = {}
        chosen: dict[str, int] = {}
        for hand, index in zip(("left", "right"), choice, strict=True):
            if index is None:
                measured[hand] = np.full(2, np.nan)
                continue
            point = proposals[index]
            kalman = self._filters[hand]
            if kalman is None:
                self._filters[hand] = self._new_filter(point, face_height)
            else:
                kalman.update(point)
            self._last_seen[hand] = time
            measured[hand] = point.copy()
            chosen[hand] = int(np.flatnonzero(near)[index])
        return HandAssignment(
            measured["left"], measured["right"], predicted["left"], predicted["right"], chosen
        )

    def _costs(
        self,
        hand: str,
        proposals: np.ndarray,
        moving: np.ndarray,
        neck: np.ndarray,
        face_height: float,
    ) -> np.ndarray:
        """Cost of each proposal for ``hand`` (inf where it may not take it)."""
        if len(proposals) == 0:
            return np.zeros(0)
        # The subject's left hand is on the image's right (larger u), and vice versa.
        side = 1.0 if hand == "left" else -1.0
        shoulder = neck + face_height * np.array([side * SHOULDER_OFFSET[0], SHOULDER_OFFSET[1]])
        reachable = np.linalg.norm(proposals - shoulder, axis=1) <= self.arm_reach * face_height
        reachable &= side * (proposals[:, 0] - neck[0]) >= -self.cross_limit * face_height
        kalman = self._filters[hand]
        if kalman is not None:
            distance = np.linalg.norm(proposals - kalman.position, axis=1)
            normalised = distance / (self.gate * face_height)
            return np.where((normalised <= 1.0) & reachable, normalised**2, np.inf)
        on_side = side * (proposals[:, 0] - neck[0]) >= self.pickup_side * face_height
        on_side &= moving >= self.min_moving
        # ... and below the top of the face: a hand is picked up where hands start (at rest,
        # in front of the body); skin-coloured walls and lamps above a person's head are
        # common, hands that rise above it are followed by their tracks.
        on_side &= proposals[:, 1] >= neck[1] - NECK_BELOW_FACE_TOP * face_height
        on_side &= reachable
        far = np.linalg.norm(proposals - shoulder, axis=1) / (self.reach * face_height)
        return np.where(on_side, 1.0 - 0.5 * np.minimum(far, 1.0), np.inf)
