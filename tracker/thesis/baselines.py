"""The thesis tracker's peers in the benchmark, on the same measurements and frame rules.

:class:`PriorOnlyEstimator` - the GMM prior without dynamics
    Each frame on its own: the exact posterior mean of the PCA-subspace GMM given that
    frame's head, neck and hand pixels (:func:`.mkf.mixture_posterior`), per arm, with the
    same measurement model as the thesis filter. What the OU dynamics add is the
    difference between the two.

:class:`ConstantVelocityEstimator` - a constant-velocity Kalman filter on measured points
    Head, neck and each hand tracked on their own in pixels, with a constant-velocity
    model (state ``u, v, du/dt, dv/dt``; white acceleration of variance ``q`` per frame,
    ``Q = q [[dt^4/4, dt^3/2], [dt^3/2, dt^2]]`` per axis; ``q`` per point from the
    training people's projected motion, :func:`fit_constant_velocity`). It has no pose
    model, so the 3D comes from fixed geometry, our documented choice:

    * depth of the body from scale: ``z = f L / |head - neck|`` (filtered pixels), with
      ``L`` the training views' median of ``|head - neck| z / f`` (the head-neck length
      as a camera sees it, foreshortening included);
    * every joint at that depth plus its mean depth offset from the neck in the training
      views; head and hands at their tracked pixels, reprojected;
    * neck to shoulders and torso: the mean training offsets in the camera frame;
    * an elbow on the straight line from shoulder to hand, where the training people's
      median upper arm and forearm lengths put it; the wrist likewise between elbow and
      hand.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from recogniser.joints import JOINTS
from recogniser.track import JointTrack
from tracker.body import CameraIntrinsics

from .estimator import POINTS, ArmModelEstimator, PoseEstimator
from .mkf import mixture_posterior
from .priors import person_frame
from .projection import CameraSampler, project_many

_J = {name: index for index, name in enumerate(JOINTS)}


class PriorOnlyEstimator(ArmModelEstimator):
    """The GMM prior without dynamics: per frame, per arm, the posterior mean."""

    def _start(self) -> None:
        pass

    def _infer_arm(self, side, dt, y, H, b, R):
        return mixture_posterior(self.model.motion, y, H, b, R)[0]


@dataclass(frozen=True)
class ConstantVelocityModel:
    """What :class:`ConstantVelocityEstimator` learns from training people.

    Attributes
    ----------
    acceleration : dict
        Per measured point (:data:`.estimator.POINTS`), the variance of its pixel
        acceleration over one frame, px^2 (``q``).
    frame_period : float
        Seconds per training frame.
    offsets : array (len(JOINTS), 3)
        Mean camera-frame offset of each joint from the neck, metres.
    head_neck : float
        Median head-neck length as the training views see it, metres.
    upper_arm, forearm, wrist_hand : float
        Median lengths, metres.
    """

    acceleration: dict[str, float]
    frame_period: float
    offsets: np.ndarray
    head_neck: float
    upper_arm: float
    forearm: float
    wrist_hand: float


def fit_constant_velocity(
    tracks: Sequence[JointTrack],
    intrinsics: CameraIntrinsics,
    cameras: CameraSampler,
    rng: np.random.Generator,
) -> ConstantVelocityModel:
    """Learn the constant-velocity baseline's constants from training tracks, each seen by
    one random virtual camera (the same ranges the pose model is trained with)."""
    accelerations: dict[str, list[np.ndarray]] = {name: [] for name in POINTS}
    offsets, periods = [], []
    lengths: dict[str, list[np.ndarray]] = {
        "seen_head_neck": [],
        "upper": [],
        "fore": [],
        "hand": [],
    }
    for track in tracks:
        positions = person_frame(track.positions)
        R, t = cameras.sample(np.nanmedian(positions[:, _J["torso"]], axis=0)[None], rng)
        R, t = np.repeat(R, len(positions), 0), np.repeat(t, len(positions), 0)
        pixels, depth = project_many(positions, intrinsics.matrix, R, t)
        # the head-neck length as the camera sees it (foreshortened), in metres
        seen = np.linalg.norm(pixels[:, _J["head"]] - pixels[:, _J["neck"]], axis=1)
        lengths["seen_head_neck"].append(seen * depth[:, _J["neck"]] / intrinsics.fx)
        camera_frame = np.einsum("nij,nkj->nki", R, positions) + t[:, None]
        offsets.append(camera_frame - camera_frame[:, _J["neck"] : _J["neck"] + 1])
        step = np.diff(track.times)
        period = float(np.median(step))
        periods.append(period)
        regular = (step[1:] < 1.5 * period) & (step[:-1] < 1.5 * period)
        for name in POINTS:
            second = np.diff(pixels[:, _J[name]], n=2, axis=0)[regular]
            accelerations[name].append(second[np.isfinite(second).all(axis=1)])
        for key, (a, b) in {
            "upper": ("shoulder_left", "elbow_left"),
            "fore": ("elbow_left", "wrist_left"),
            "hand": ("wrist_left", "hand_left"),
        }.items():
            lengths[key].append(np.linalg.norm(positions[:, _J[a]] - positions[:, _J[b]], axis=1))
    median = {key: float(np.nanmedian(np.concatenate(v))) for key, v in lengths.items()}
    return ConstantVelocityModel(
        acceleration={
            name: float(np.mean(np.concatenate(v) ** 2)) for name, v in accelerations.items()
        },
        frame_period=float(np.median(periods)),
        offsets=np.nanmean(np.concatenate(offsets), axis=0),
        head_neck=median["seen_head_neck"],
        upper_arm=median["upper"],
        forearm=median["fore"],
        wrist_hand=median["hand"],
    )


class ConstantVelocityEstimator(PoseEstimator):
    """Constant-velocity Kalman filters on the measured points, 3D by fixed geometry.

    Parameters
    ----------
    model : ConstantVelocityModel
    model_intrinsics : CameraIntrinsics
        The camera the constants were learnt in (the pose model's).
    intrinsics : CameraIntrinsics, optional
        The measurements' camera.
    measurement_noise : float
        Pixel noise standard deviation of every measured point.
    **frames
        ``lost_after``, ``arm_lost_after`` of :class:`.estimator.PoseEstimator`.
    """

    def __init__(
        self,
        model: ConstantVelocityModel,
        model_intrinsics: CameraIntrinsics,
        intrinsics: CameraIntrinsics | None = None,
        *,
        measurement_noise: float = 10.0,
        **frames: float,
    ) -> None:
        self.model = model
        self._r = float(measurement_noise) ** 2
        super().__init__(model_intrinsics, intrinsics, **frames)
        self._r *= float(self._pixel_scale.mean()) ** 2

    def _start(self) -> None:
        # per point: state (u, v, du, dv) and its covariance, None until first measured
        self._states: dict[str, tuple[np.ndarray, np.ndarray] | None] = dict.fromkeys(POINTS)

    def _estimate(self, dt, points):
        tracked = {}
        for name in POINTS:
            tracked[name] = self._track(name, dt, points[name])
        fx = self.model_intrinsics.fx
        n = len(JOINTS)
        joints = np.full((n, 3), np.nan)
        pixels = np.full((n, 2), np.nan)
        head, neck = tracked["head"], tracked["neck"]
        if head is None or neck is None:
            return joints, pixels
        span = max(float(np.linalg.norm(head - neck)), 1.0)
        depth_neck = fx * self.model.head_neck / span  # z = f L / |head - neck|
        offsets = self.model.offsets
        neck_3d = self._reproject(neck, np.array(depth_neck))
        for name in ("neck", "shoulder_left", "shoulder_right", "torso"):
            joints[_J[name]] = neck_3d + offsets[_J[name]]
        for name in ("head", "hand_left", "hand_right"):
            if tracked[name] is not None:
                depth = depth_neck + offsets[_J[name], 2]
                joints[_J[name]] = self._reproject(tracked[name], np.array(depth))
        m = self.model
        for side in ("left", "right"):
            shoulder, hand = joints[_J[f"shoulder_{side}"]], joints[_J[f"hand_{side}"]]
            reach = m.upper_arm + m.forearm + m.wrist_hand
            joints[_J[f"elbow_{side}"]] = shoulder + (hand - shoulder) * (m.upper_arm / reach)
            wrist_at = (m.upper_arm + m.forearm) / reach
            joints[_J[f"wrist_{side}"]] = shoulder + (hand - shoulder) * wrist_at
        K = self.model_intrinsics.matrix
        with np.errstate(invalid="ignore", divide="ignore"):
            projected = joints @ K.T
            pixels = projected[:, :2] / projected[:, 2:]
        for name, value in tracked.items():
            if value is not None:
                pixels[_J[name]] = value
        return joints, pixels

    def _track(self, name: str, dt: float, measured: np.ndarray | None) -> np.ndarray | None:
        state = self._states[name]
        if state is None:
            if measured is None:
                return None
            velocity_spread = 1e4  # px^2/s^2: unknown at first
            P = np.diag([self._r, self._r, velocity_spread, velocity_spread])
            self._states[name] = (np.array([*measured, 0.0, 0.0]), P)
            return measured
        x, P = state
        if dt > 0:
            F = np.eye(4)
            F[0, 2] = F[1, 3] = dt
            q = self.model.acceleration[name] / self.model.frame_period**4  # px^2/s^4
            block = q * np.array([[dt**4 / 4, dt**3 / 2], [dt**3 / 2, dt**2]])
            Q = np.zeros((4, 4))
            Q[np.ix_([0, 2], [0, 2])] = block
            Q[np.ix_([1, 3], [1, 3])] = block
            x = F @ x  # x = F x
            P = F @ P @ F.T + Q  # P = F P F' + Q
        if measured is not None:
            H = np.eye(2, 4)
            S = H @ P @ H.T + self._r * np.eye(2)  # S = H P H' + R
            gain = P @ H.T @ np.linalg.inv(S)
            x = x + gain @ (measured - H @ x)
            P = P - gain @ S @ gain.T
        self._states[name] = (x, P)
        return x[:2]
