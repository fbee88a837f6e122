"""The generated person's body: bone lengths from a height, arms posed by two-bone IK, and
the body placed in front of the camera.

Model
-----
Points are first built in the **body frame**: origin at the hip midpoint, ``x`` the person's
own left, ``y`` up, ``z`` the direction they face (so ``x = y cross z``, as in the canonical
frame of a person facing the camera). Lengths are fractions of the standing height ``h``,
measured between Kinect-style joint centres (medians of MSRC-12 and UTKinect adults, who
are about 1.75 m: trunk 0.37-0.40 m, shoulders 0.30-0.36 m apart, ``Spine`` 0.63 of the way
down from the shoulder midpoint, ``ShoulderCenter`` ~0.1 m above it), each varied by
+-7 % per person so proportions differ too:

==============================  ========
hip midpoint to shoulder midpoint  0.22 h
torso (mid-spine) above the hips   0.37 x trunk
neck above the shoulder midpoint   0.06 h
head above the neck                0.10 h
half the shoulder width            0.095 h
upper arm                          0.165 h
forearm (elbow to wrist)           0.145 h
wrist to hand (palm)               0.045 h
==============================  ========

A hand is placed at a target; the elbow follows by two-bone inverse kinematics with the
elbow swung down and out (a per-person swivel), the wrist on the elbow-hand line. A target
out of reach is pulled back along the shoulder-target line to 98 % of the arm's length, as
an arm would stop. The upper body leans forward or back by a per-person angle about the
hips. The body frame is placed in the camera's canonical frame by the hip midpoint's
position and the yaw of the facing direction (yaw 0 faces the camera, ``z`` towards it).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from recogniser.joints import JOINTS

SIDES: dict[str, float] = {"left": 1.0, "right": -1.0}
"""Body side -> sign of the body-frame ``x`` (the person's own left is +x)."""


@dataclass(frozen=True)
class Body:
    """One person's dimensions (metres) and posture habits.

    Attributes
    ----------
    height : float
        Standing height.
    trunk, torso_rise, neck_rise, head_rise, shoulder_half : float
        Hip midpoint to shoulder midpoint; torso above the hips; neck above the shoulder
        midpoint; head above the neck; half the shoulder width.
    upper_arm, forearm, hand : float
        Shoulder-elbow, elbow-wrist and wrist-hand lengths.
    lean : float
        Forward lean of the upper body about the hips (radians; negative leans back).
    elbow_out, elbow_back : float
        The elbow's swivel: how far it swings outward and backward of straight down.
    """

    height: float
    trunk: float
    torso_rise: float
    neck_rise: float
    head_rise: float
    shoulder_half: float
    upper_arm: float
    forearm: float
    hand: float
    lean: float
    elbow_out: float
    elbow_back: float

    @classmethod
    def of_height(cls, height: float, rng: np.random.Generator) -> Body:
        """A body of ``height`` metres with its proportions and habits drawn from ``rng``."""

        def part(fraction: float) -> float:
            return float(fraction * height * rng.uniform(0.93, 1.07))

        trunk = part(0.22)
        return cls(
            height=float(height),
            trunk=trunk,
            torso_rise=0.37 * trunk,
            neck_rise=part(0.06),
            head_rise=part(0.10),
            shoulder_half=part(0.095),
            upper_arm=part(0.165),
            forearm=part(0.145),
            hand=part(0.045),
            lean=float(np.radians(rng.uniform(-4.0, 8.0))),
            elbow_out=float(rng.uniform(0.2, 0.6)),
            elbow_back=float(rng.uniform(0.0, 0.3)),
        )

    @property
    def scale(self) -> float:
        """Height relative to a 1.75 m adult (the people the gates were tuned on)."""
        return self.height / 1.75

    @property
    def reach(self) -> float:
        """Shoulder to hand with the arm straight."""
        return self.upper_arm + self.forearm + self.hand

    @property
    def torso(self) -> np.ndarray:
        """The torso joint in the body frame, upright (before the lean)."""
        return np.array([0.0, self.torso_rise, 0.0])

    @property
    def torso_joint(self) -> np.ndarray:
        """Where the torso joint ends up in the body frame, after the lean."""
        return _lean_matrix(self.lean) @ self.torso

    def shoulder(self, side: str) -> np.ndarray:
        """A shoulder in the body frame, upright (before the lean)."""
        return np.array([SIDES[side] * self.shoulder_half, self.trunk, 0.0])

    @property
    def head(self) -> np.ndarray:
        return np.array([0.0, self.trunk + self.neck_rise + self.head_rise, 0.02 * self.scale])

    def rest_hand(self, side: str) -> np.ndarray:
        """Where a hand hangs with the arm relaxed at the side."""
        return self.shoulder(side) + np.array(
            [SIDES[side] * 0.04, -0.92 * self.reach, 0.05 * self.scale]
        )

    def joints(self, hand_left: np.ndarray, hand_right: np.ndarray) -> np.ndarray:
        """Every canonical joint ``(T, len(JOINTS), 3)`` in the body frame for hand targets.

        Parameters
        ----------
        hand_left, hand_right : array (T, 3)
            Where each hand should be, in the body frame (upright coordinates: the lean
            moves the shoulders, not the targets).
        """
        n = len(hand_left)
        out = np.empty((n, len(JOINTS), 3))
        lean = _lean_matrix(self.lean)
        fixed = {
            "torso": self.torso,
            "neck": np.array([0.0, self.trunk + self.neck_rise, 0.0]),
            "head": self.head,
        }
        for name, point in fixed.items():
            out[:, JOINTS.index(name)] = lean @ point
        for side, target in (("left", hand_left), ("right", hand_right)):
            shoulder = lean @ self.shoulder(side)
            elbow, wrist, hand = self._arm(shoulder, np.asarray(target, float), SIDES[side])
            out[:, JOINTS.index(f"shoulder_{side}")] = shoulder
            out[:, JOINTS.index(f"elbow_{side}")] = elbow
            out[:, JOINTS.index(f"wrist_{side}")] = wrist
            out[:, JOINTS.index(f"hand_{side}")] = hand
        return out

    def _arm(
        self, shoulder: np.ndarray, target: np.ndarray, sign: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Two-bone IK: elbow, wrist and (reachable) hand for hand targets ``(T, 3)``."""
        a, b = self.upper_arm, self.forearm + self.hand
        offset = target - shoulder
        distance = np.linalg.norm(offset, axis=1, keepdims=True)
        direction = offset / np.maximum(distance, 1e-9)
        distance = np.clip(distance, abs(a - b) + 0.02, 0.98 * (a + b))
        hand = shoulder + direction * distance
        # Law of cosines: the angle at the shoulder between the shoulder-hand line and the arm.
        cos_angle = np.clip((a**2 + distance**2 - b**2) / (2 * a * distance), -1.0, 1.0)
        swivel = np.array([sign * self.elbow_out, -1.0, -self.elbow_back])
        side_dir = swivel - (direction @ swivel)[:, None] * direction
        norm = np.linalg.norm(side_dir, axis=1, keepdims=True)
        # A hand straight along the swivel direction leaves no plane: swing the elbow outward.
        outward = np.array([sign, 0.0, 0.0])
        fallback = outward - (direction @ outward)[:, None] * direction
        side_dir = np.where(norm > 1e-6, side_dir, fallback)
        side_dir /= np.maximum(np.linalg.norm(side_dir, axis=1, keepdims=True), 1e-9)
        elbow = shoulder + a * (cos_angle * direction + np.sqrt(1 - cos_angle**2) * side_dir)
        wrist = elbow + (self.forearm / b) * (hand - elbow)
        return elbow, wrist, hand


def _lean_matrix(angle: float) -> np.ndarray:
    """Rotation about the body's left axis tipping the upper body forward by ``angle``."""
    c, s = np.cos(angle), np.sin(angle)
    # Forward lean takes up (y) towards forward (z): y' = c y - s z, z' = s y + c z.
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def yaw_matrix(yaw: float | np.ndarray) -> np.ndarray:
    """Body frame -> camera frame rotation(s) about the vertical for a facing ``yaw``.

    Columns are the person's left, up and forward in the camera frame: yaw 0 faces the
    camera (forward = +z), positive yaw turns the person towards the camera's right (+x).
    """
    yaw = np.asarray(yaw, float)
    c, s = np.cos(yaw), np.sin(yaw)
    zero, one = np.zeros_like(yaw), np.ones_like(yaw)
    return np.stack(
        [np.stack([c, zero, s], -1), np.stack([zero, one, zero], -1), np.stack([-s, zero, c], -1)],
        -2,
    )


def place(points: np.ndarray, root: np.ndarray, yaw: np.ndarray) -> np.ndarray:
    """Body-frame points ``(T, J, 3)`` to the camera frame, given the hips' position ``(T, 3)``
    and the facing yaw ``(T,)`` per sample."""
    rotation = yaw_matrix(yaw)  # (T, 3, 3)
    return np.einsum("tij,tkj->tki", rotation, points) + root[:, None, :]


def facing(yaw: float) -> np.ndarray:
    """The facing direction in the camera frame for a yaw."""
    return yaw_matrix(yaw) @ np.array([0.0, 0.0, 1.0])
