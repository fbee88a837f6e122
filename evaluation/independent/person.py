"""A person's body: size, proportions, handedness and how their arms rest.

Frames
------
Everything a person does is written in their **level body frame**: origin at their torso
joint (mid-spine) when standing upright, axes ``(left, up, forward)`` of the person (their
own left, against gravity, the way they face), turning with them but never leaning. At
yaw 0 the person faces the camera and this frame is parallel to the canonical frame
(x = their left = the camera's right, y up, z towards the camera).

Proportions (fractions of stature ``H``, each varied per person)
-----------------------------------------------------------------
Grounded in the Kinect skeletons of MSRC-12, MSR Action3D and a LabanotationSuite take
(adults: head 0.49-0.55 m and neck 0.29-0.36 m above the torso joint, shoulder joints
0.23 m above it and 0.23-0.42 m apart, upper arm 0.26-0.29 m, forearm 0.28-0.32 m, hand
joint 0.07-0.08 m beyond the wrist):

==========================  ==================  ==========================
quantity                    fraction of ``H``   adult of 1.75 m
==========================  ==================  ==========================
hip pivot above the floor   0.50-0.55           0.88-0.96 m
torso joint above the hip   0.09-0.11           0.16-0.19 m
shoulders above the torso   0.125-0.145         0.22-0.25 m
neck above the torso        0.175-0.20          0.31-0.35 m
head above the neck         0.10-0.125 (+0.02   0.18-0.22 m
                            for children)
shoulder half-width         0.085-0.115         0.15-0.20 m
upper arm                   0.155-0.175         0.27-0.31 m
forearm                     0.145-0.170         0.25-0.30 m
wrist to hand joint         0.040-0.050         0.07-0.09 m
==========================  ==================  ==========================

Stature: adults 1.50-1.95 m, children (15 % of people) 1.05-1.45 m. Handedness: 12 %
left-handed. Habitual forward lean 0-8 degrees. Elbow swivel (how far the elbows point
out) 0.2-0.9. Relaxed arms (:data:`REST_STYLES`): hanging at the sides (60 %), hands in
the front pockets (12 %), on the hips (10 %), clasped behind the back (10 %), held loosely
in front of the belly (8 %).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

LEFT, RIGHT = 0, 1
"""Hand indices (the person's own left and right)."""

HAND_JOINTS = ("hand_left", "hand_right")

REST_STYLES = ("hang", "pockets", "hips", "behind_back", "front")
_REST_WEIGHTS = (0.60, 0.12, 0.10, 0.10, 0.08)

REFERENCE_REACH = 0.63
"""Shoulder-to-hand-joint length of a 1.75 m adult; strokes scale with reach over this."""


def side_sign(side: int) -> float:
    """+1 for the left hand (the level frame's +left axis), -1 for the right."""
    return 1.0 if side == LEFT else -1.0


@dataclass(frozen=True)
class Person:
    """One person's body, in metres (see the module docstring for the ranges)."""

    stature: float
    child: bool
    dominant: int
    hip_height: float
    torso_above_hip: float
    shoulder_above_torso: float
    neck_above_torso: float
    head_above_neck: float
    head_forward: float
    shoulder_half_width: float
    upper_arm: float
    forearm: float
    hand_offset: float
    elbow_out: float
    lean: float
    rest_style: str
    rest: np.ndarray  # (2, 3) relaxed hand positions, level frame
    hang: np.ndarray  # (2, 3) arms hanging at the sides, level frame

    @property
    def reach(self) -> float:
        """Shoulder to hand joint with the arm straight."""
        return self.upper_arm + self.forearm + self.hand_offset

    @property
    def scale(self) -> float:
        """Reach relative to a 1.75 m adult: strokes and gestures scale with it."""
        return self.reach / REFERENCE_REACH

    @property
    def head(self) -> np.ndarray:
        """The head joint (centre of the head), level frame, upright."""
        return np.array([0.0, self.neck_above_torso + self.head_above_neck, self.head_forward])

    def shoulder(self, side: int, lean: float = 0.0) -> np.ndarray:
        """A shoulder joint in the level frame, the trunk leaning forward by ``lean`` rad."""
        upright = np.array(
            [side_sign(side) * self.shoulder_half_width, self.shoulder_above_torso, 0]
        )
        return lean_point(upright, lean, self.torso_above_hip)

    def reachable(self, points: np.ndarray, side: int, lean: float = 0.0) -> bool:
        """Whether the hand can be at every point (level frame) without a locked or folded
        arm: between 0.3 and 0.93 of the reach from the shoulder."""
        distance = np.linalg.norm(np.asarray(points) - self.shoulder(side, lean), axis=-1)
        return bool(np.all(distance <= 0.93 * self.reach) and np.all(distance >= 0.3 * self.reach))


def lean_point(point: np.ndarray, lean: float, torso_above_hip: float) -> np.ndarray:
    """A trunk point (level frame, upright) with the trunk pitched forward by ``lean`` rad
    about the hip pivot, which sits ``torso_above_hip`` below the torso joint."""
    pivot = np.array([0.0, -torso_above_hip, 0.0])
    c, s = np.cos(lean), np.sin(lean)
    rel = np.asarray(point, dtype=float) - pivot
    # rotation about the left axis that tips up towards forward: y' = c y - s z, z' = s y + c z
    return pivot + np.array([rel[0], c * rel[1] - s * rel[2], s * rel[1] + c * rel[2]])


def draw_person(rng: np.random.Generator) -> Person:
    """A random person (ranges in the module docstring)."""
    child = bool(rng.random() < 0.15)
    stature = float(rng.uniform(1.05, 1.45) if child else rng.uniform(1.50, 1.95))
    h = stature
    shoulder_half_width = h * rng.uniform(0.085, 0.115)
    shoulder_above_torso = h * rng.uniform(0.125, 0.145)
    torso_above_hip = h * rng.uniform(0.09, 0.11)
    upper_arm = h * rng.uniform(0.155, 0.175)
    forearm = h * rng.uniform(0.145, 0.170)
    hand_offset = h * rng.uniform(0.040, 0.050)
    reach = upper_arm + forearm + hand_offset
    k = reach / REFERENCE_REACH
    style = REST_STYLES[int(rng.choice(len(REST_STYLES), p=_REST_WEIGHTS))]
    shoulder_up = shoulder_above_torso
    hang = np.zeros((2, 3))
    rest = np.zeros((2, 3))
    for side in (LEFT, RIGHT):
        sign = side_sign(side)
        out = rng.uniform(0.03, 0.08) * k
        fwd = rng.uniform(0.0, 0.10) * k
        drop = np.sqrt((0.92 * reach) ** 2 - out**2 - fwd**2)
        hang[side] = [sign * (shoulder_half_width + out), shoulder_up - drop, fwd]
        rest[side] = {
            "hang": hang[side],
            "pockets": [
                sign * (shoulder_half_width - 0.03 * k),
                -torso_above_hip - 0.04 * k,
                0.07 * k,
            ],
            "hips": [
                sign * (shoulder_half_width + 0.02 * k),
                -torso_above_hip + 0.03 * k,
                -0.03 * k,
            ],
            "behind_back": [sign * 0.06 * k, -torso_above_hip - 0.03 * k, -0.14 * k],
            "front": [sign * 0.07 * k, -0.13 * k, 0.22 * k],
        }[style]
    return Person(
        stature=stature,
        child=child,
        dominant=LEFT if rng.random() < 0.12 else RIGHT,
        hip_height=h * rng.uniform(0.50, 0.55),
        torso_above_hip=torso_above_hip,
        shoulder_above_torso=shoulder_above_torso,
        neck_above_torso=h * rng.uniform(0.175, 0.20),
        head_above_neck=h * (rng.uniform(0.10, 0.125) + (0.02 if child else 0.0)),
        head_forward=h * rng.uniform(0.0, 0.02),
        shoulder_half_width=shoulder_half_width,
        upper_arm=upper_arm,
        forearm=forearm,
        hand_offset=hand_offset,
        elbow_out=float(rng.uniform(0.2, 0.9)),
        lean=float(np.radians(rng.uniform(0.0, 8.0))),
        rest_style=style,
        rest=rest,
        hang=hang,
    )
