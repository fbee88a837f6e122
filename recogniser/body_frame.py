"""The person's body frame over one window: where the body is, which way it faces, how long
the arms are, and each hand's position in it, from whatever joints the tracker sent.

Model
-----
* **Reference point** (per frame): the shoulder centre (the mean of both shoulders). It is
  where every tracker we know of has joints: the thesis's monocular tracker sends no torso,
  some trackers list a torso or neck they never send. Which reference a window uses is
  decided **from the data of that window**, never from the joint names a tracker lists: the
  shoulder centre if both shoulders are tracked in at least ``min_coverage`` of its frames,
  else the neck, else the torso, each shifted by its offset from the shoulder centre
  (:class:`Offsets`, measured on this person while both were tracked, with body-model
  defaults before that). No reference tracked in enough frames: the person is not tracked.
* **Facing**: the yaw of the shoulder line (:func:`recogniser.normalise.body_yaw`); 0 when
  the shoulders are not tracked.
* **Body frame**: origin the reference, ``x`` along the shoulder line (the person's left),
  ``y`` up, ``z`` forward (the direction they face). Hand paths in it are what the
  recogniser classifies, so sway and walking cancel and the camera's placement does not
  matter.
* **Arm length** ``A``: the median of shoulder-elbow plus elbow-hand over the window's
  tracked frames (else 1.9 shoulder widths, else 0.62 m), clipped to 0.3-1.0 m. Heights and
  reaches are in units of ``A``, so a child and a tall adult are judged alike:
  **elevation** ``e = (hand - shoulder)_y / A`` (-1 hanging straight down, 0 level with the
  shoulder, 1 straight up); **reach** ``r = (hand - shoulder)_z / A`` (forward);
  **outward** ``o`` the same sideways, positive away from the body's midline.

Body proportions behind the defaults (``evaluation/body.py``, medians of MSRC-12 and
UTKinect adults): the neck (Kinect ShoulderCenter) about 0.03-0.1 m above the shoulder
centre, the torso (mid-spine) about 0.25 m below it; half the shoulder width about a
quarter of the arm's length.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from .normalise import body_yaw

SHOULDERS = ("shoulder_left", "shoulder_right")
FALLBACKS = ("neck", "torso")
"""Joints that stand in for the shoulder centre, in order of preference."""
DEFAULT_OFFSET = {"neck": np.array([0.0, -0.05, 0.0]), "torso": np.array([0.0, 0.25, 0.0])}
"""Shoulder centre minus the joint (metres, body frame) before this person was measured."""
DEFAULT_ARM = 0.62
ARM_LIMITS = (0.3, 1.0)


@dataclass
class Offsets:
    """Shoulder centre minus neck / torso in the body frame, learnt from one person's frames.

    An exponential average over windows in which both were tracked (``rate`` per window), so a
    stream that loses its shoulders later keeps a reference at the right height.
    """

    rate: float = 0.1
    values: dict[str, np.ndarray] = field(default_factory=lambda: dict(DEFAULT_OFFSET))
    measured: dict[str, bool] = field(default_factory=dict)

    def update(self, joint: str, offset: np.ndarray) -> None:
        if not np.isfinite(offset).all():
            return
        if not self.measured.get(joint):
            self.values[joint] = offset.copy()
            self.measured[joint] = True
        else:
            self.values[joint] = (1 - self.rate) * self.values[joint] + self.rate * offset

    def reset(self) -> None:
        self.values = dict(DEFAULT_OFFSET)
        self.measured = {}


@dataclass(frozen=True)
class Hand:
    """One hand over the window, in the body frame (NaN where untracked).

    ``path (T, 3)`` relative to the reference; ``elevation``, ``reach``, ``outward`` per frame
    in arm lengths (module docstring); ``tracked`` per frame.
    """

    joint: str
    path: np.ndarray
    elevation: np.ndarray
    reach: np.ndarray
    outward: np.ndarray
    tracked: np.ndarray


@dataclass(frozen=True)
class BodyFrame:
    """One window's body frame: the reference used (``"shoulders"``, ``"neck"``, ``"torso"``
    or None: the person is not tracked), the fraction of frames it covers, the facing yaw,
    the arm length, the hands, and the head's path (NaN where not sent)."""

    reference: str | None
    coverage: float
    yaw: float
    arm: float
    hands: dict[str, Hand]
    head: np.ndarray
    referenced: np.ndarray
    """Per frame: whether the reference was tracked."""

    def since(self, first: int) -> BodyFrame:
        """The same body frame over frames ``first:`` (a shorter window ending at the same
        time): same reference, facing and arm length, coverage recomputed."""
        hands = {
            name: Hand(
                h.joint,
                h.path[first:],
                h.elevation[first:],
                h.reach[first:],
                h.outward[first:],
                h.tracked[first:],
            )
            for name, h in self.hands.items()
        }
        referenced = self.referenced[first:]
        coverage = float(referenced.mean()) if referenced.size else 0.0
        return BodyFrame(
            self.reference, coverage, self.yaw, self.arm, hands, self.head[first:], referenced
        )


def _rotation(yaw: float) -> np.ndarray:
    """The matrix taking camera-frame vectors into the body frame (undoing ``yaw``)."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def _tracked(points: np.ndarray) -> np.ndarray:
    return ~np.isnan(points).any(axis=-1)


def body_frame(
    positions: np.ndarray,
    joint_names: Sequence[str],
    candidates: Sequence[str],
    min_coverage: float,
    offsets: Offsets | None = None,
) -> BodyFrame:
    """The body frame of a window of frames ``(T, J, 3)`` (canonical frame, NaN = untracked).

    Parameters
    ----------
    positions : array (T, J, 3)
    joint_names : sequence of str
        Names of the J joints (those absent are simply not used).
    candidates : sequence of str
        The hands (``hand_left`` / ``hand_right``) to express in the body frame.
    min_coverage : float
        Fraction of frames a reference must be tracked in to be used.
    offsets : Offsets, optional
        This person's neck/torso offsets (updated here when both are seen).

    Examples
    --------
    >>> names = ("shoulder_left", "shoulder_right", "hand_right")
    >>> frame = np.array([[[0.2, 1.4, 0.0], [-0.2, 1.4, 0.0], [-0.2, 1.4, 0.6]]])
    >>> body = body_frame(frame, names, ("hand_right",), 0.8)
    >>> body.reference, round(float(body.hands["hand_right"].reach[0]), 2)  # 0.6 m / (1.9 x 0.4 m)
    ('shoulders', 0.79)
    """
    offsets = offsets if offsets is not None else Offsets()
    index = {name: i for i, name in enumerate(joint_names)}
    n = positions.shape[0]

    def joint(name: str) -> np.ndarray:
        return positions[:, index[name]] if name in index else np.full((n, 3), np.nan)

    left, right = joint(SHOULDERS[0]), joint(SHOULDERS[1])
    centre = 0.5 * (left + right)
    both = _tracked(centre)
    yaw = body_yaw(left, right) if both.any() else 0.0
    rotation = _rotation(yaw)
    reference_name, reference = None, np.full((n, 3), np.nan)
    coverage = float(both.mean()) if n else 0.0
    if n and coverage >= min_coverage:
        reference_name, reference = "shoulders", centre
    for name in FALLBACKS:
        stand_in = joint(name)
        seen = _tracked(stand_in)
        common = both & seen
        if common.any():
            offsets.update(name, np.median((centre - stand_in)[common] @ rotation.T, axis=0))
        if reference_name is None and n and seen.mean() >= min_coverage:
            reference_name = name
            reference = stand_in + offsets.values[name] @ rotation  # body frame -> camera
            coverage = float(seen.mean())
    if reference_name is None:
        coverage = max([coverage] + [float(_tracked(joint(f)).mean()) for f in FALLBACKS if n])
    referenced = _tracked(reference)
    width = np.linalg.norm(left - right, axis=1)
    hands: dict[str, Hand] = {}
    lengths = []
    for name in candidates:
        side = name.rsplit("_", 1)[-1]
        shoulder, elbow = joint(f"shoulder_{side}"), joint(f"elbow_{side}")
        hand = joint(name)
        bones = np.linalg.norm(shoulder - elbow, axis=1) + np.linalg.norm(elbow - hand, axis=1)
        lengths.append(bones[np.isfinite(bones)])
    finite_width = width[np.isfinite(width)]
    arm = float(np.median(np.concatenate(lengths))) if sum(map(len, lengths)) else np.nan
    if not np.isfinite(arm):
        arm = 1.9 * float(np.median(finite_width)) if finite_width.size else DEFAULT_ARM
    arm = float(np.clip(arm, *ARM_LIMITS))
    half = 0.5 * float(np.median(finite_width)) if finite_width.size else 0.25 * arm
    for name in candidates:
        side = name.rsplit("_", 1)[-1]
        sign = 1.0 if side == "left" else -1.0
        path = (joint(name) - reference) @ rotation.T
        # The shoulder in the body frame: half a shoulder width to the side of the centre.
        from_shoulder = path - np.array([sign * half, 0.0, 0.0])
        hands[name] = Hand(
            joint=name,
            path=path,
            elevation=from_shoulder[:, 1] / arm,
            reach=from_shoulder[:, 2] / arm,
            outward=sign * from_shoulder[:, 0] / arm,
            tracked=_tracked(path),
        )
    head = (joint("head") - reference) @ rotation.T
    return BodyFrame(reference_name, coverage, yaw, arm, hands, head, referenced)
