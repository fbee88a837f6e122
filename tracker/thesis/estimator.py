"""Pose estimators: a frame's measurements in, a 3D body pose out.

:class:`ThesisPoseEstimator` is the thesis's tracker: for each arm (:mod:`.layout`) a
mixture Kalman filter (:mod:`.mkf`) over the OU mixture of a :class:`.model.PoseModel`,
measuring head, neck and that arm's hand ``(u, v)``; 3D by reprojection (:mod:`.projection`)
of each joint's tracked pixels and depth. By default the unmeasured joints are read from
the GMM prior given the filtered measured ones (``readout``, see the class). The baselines
of :mod:`.baselines` share the frame handling of :class:`PoseEstimator`.

Measurement model
-----------------
With ``m, W`` the subspace mean and basis and ``rows`` the measured state rows::

    y = W[rows] s + m[rows] + v,    v ~ N(0, sigma^2 I + E[rows, rows])

``sigma`` the front end's pixel noise (``measurement_noise``; the thesis's R = 100 I px^2
is 10 px) and ``E`` the subspace's residual covariance (what the subspace cannot explain
is noise to it). A point the front end did not measure (NaN, infinite) drops its rows.
Measurements in another camera's pixels are mapped to the model camera's
(``u_model = c_model + f_model (u - c) / f``), the output back.

Camera pose: a justified simplification
---------------------------------------
The thesis's state also carries the camera's roll, pitch, yaw and translation relative to
the person. The pose reported here is in the camera's own frame (:mod:`tracker.body`),
which needs only the intrinsics: ``X = P[:, :3]^-1 ([u z, v z, z] - P[:, 3])`` with
``P = K [I | 0]``. How the camera may stand relative to the person is instead part of the
prior: the training poses are seen by randomised virtual cameras (:mod:`.priors`), so the
mixture spreads over the views. A camera pose in the room (for ``user_ned``) is a
configured transform applied afterwards, by the caller.

Lost tracking
-------------
Nothing is invented: before the first face, and after ``lost_after`` seconds without one,
the pose is :meth:`BodyPose.lost` and the filters restart at the next face. In between,
the filters coast on the motion model (state ``"coasting"``). An arm whose hand has not
been measured for ``arm_lost_after`` seconds (or ever) reports its elbow, wrist and hand as
NaN: the model's guess is not a measurement, and the recogniser must not gesture with it.
Time running backwards restarts the filters, and so does a numerically broken filter
(the frame is reported lost).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from recogniser.joints import JOINTS
from tracker.body import BodyMeasurement, BodyPose, CameraIntrinsics, camera_to_canonical

from .layout import MEASURED_ROWS, SIDES, canonical_columns, from_state, mirror_u
from .mkf import MixtureKalmanFilter, mixture_posterior
from .model import PoseModel, load_model
from .projection import projection_matrix, reproject

READOUTS: tuple[str, ...] = ("prior", "filter")

DEFAULT_PARTICLES = 100
"""Particles per arm. The thesis used ~500; the benchmark (``bench/tracker_pose_bench.py``)
measures the error and the time per frame at several counts."""

POINTS: tuple[str, ...] = ("head", "neck", "hand_left", "hand_right")
"""The measured points, as :class:`~tracker.body.BodyMeasurement` names them."""

_ARM_ONLY_OF = {s: [JOINTS.index(f"{j}_{s}") for j in ("elbow", "wrist", "hand")] for s in SIDES}


class PoseEstimator:
    """Frame handling shared by every estimator: clocks, lost tracking, output frames.

    Subclasses implement :meth:`_start` (forget everything, start from the prior) and
    :meth:`_estimate` (one frame of measured points to joints); see the module docstring
    for the rules applied around them.

    Parameters
    ----------
    model_intrinsics : CameraIntrinsics
        The camera the estimator works in.
    intrinsics : CameraIntrinsics, optional
        The camera the measurements come from (default: the model's).
    lost_after, arm_lost_after : float
        Seconds without a face (without an arm's hand) before the pose (the arm) is lost.
    """

    def __init__(
        self,
        model_intrinsics: CameraIntrinsics,
        intrinsics: CameraIntrinsics | None = None,
        *,
        lost_after: float = 0.5,
        arm_lost_after: float = 1.0,
    ) -> None:
        self.model_intrinsics = model_intrinsics
        self.intrinsics = intrinsics or model_intrinsics
        self.lost_after = float(lost_after)
        self.arm_lost_after = float(arm_lost_after)
        m, c = model_intrinsics, self.intrinsics
        self._pixel_scale = np.array([m.fx / c.fx, m.fy / c.fy])
        self._camera_centre = np.array([c.cx, c.cy])
        self._model_centre = np.array([m.cx, m.cy])
        self._projection = projection_matrix(m.matrix, np.eye(3), np.zeros(3))
        self.reset()

    def reset(self) -> None:
        """Forget the person: the next frame with a face starts afresh."""
        self._started = False
        self._lost = False
        self._last_time = -np.inf
        self._last_face = -np.inf
        self._last_hand = {side: -np.inf for side in SIDES}

    def step(self, measurement: BodyMeasurement) -> BodyPose:
        """Estimate the pose at ``measurement.time`` from this frame's measurements."""
        time = float(measurement.time)
        if not np.isfinite(time):
            raise ValueError(f"measurement time must be finite, got {measurement.time!r}")
        points = {name: self._to_model(getattr(measurement, name), name) for name in POINTS}
        has_face = points["head"] is not None or points["neck"] is not None
        if self._started and time < self._last_time:
            self.reset()  # a new stream (a replay restarted): never predict backwards
        if not self._started:
            if not has_face:
                return BodyPose.lost(time, "lost" if self._lost else "no face")
            self._start()
            self._started, self._lost, dt = True, False, 0.0
        else:
            dt = time - self._last_time
            if not has_face and time - self._last_face > self.lost_after:
                self.reset()
                self._lost = True  # say "lost" (not "no face") until a face comes back
                return BodyPose.lost(time, "lost")
        self._last_time = time
        if has_face:
            self._last_face = time
        for side in SIDES:
            if points[f"hand_{side}"] is not None:
                self._last_hand[side] = time
        try:
            camera_joints, model_pixels = self._estimate(dt, points)
        except (FloatingPointError, np.linalg.LinAlgError):
            # numerically broken state (never seen in the benchmark): start again rather
            # than crash the tracker or publish invented joints
            self.reset()
            self._lost = True
            return BodyPose.lost(time, "lost")
        for side in SIDES:
            if time - self._last_hand[side] > self.arm_lost_after:
                camera_joints[_ARM_ONLY_OF[side]] = np.nan
                model_pixels[_ARM_ONLY_OF[side]] = np.nan
        pixels = (model_pixels - self._model_centre) / self._pixel_scale + self._camera_centre
        state = "tracking" if has_face else "coasting"
        return BodyPose(time, camera_to_canonical(camera_joints), pixels, True, state)

    # -- for subclasses ---------------------------------------------------------------------

    def _start(self) -> None:
        raise NotImplementedError

    def _estimate(
        self, dt: float, points: dict[str, np.ndarray | None]
    ) -> tuple[np.ndarray, np.ndarray]:
        """Joints ``(len(JOINTS), 3)`` in the OpenCV camera frame and their model-camera
        pixels ``(len(JOINTS), 2)`` (NaN where not estimated), from the measured points in
        model-camera pixels (None where not measured), ``dt`` seconds after the last frame."""
        raise NotImplementedError

    def _reproject(self, pixels: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """Camera-frame points from model-camera pixels and depths."""
        return reproject(pixels, depth, self._projection)

    def _to_model(self, point: np.ndarray, name: str) -> np.ndarray | None:
        value = np.asarray(point, float)
        if value.shape != (2,):
            raise ValueError(f"measurement {name} must be (u, v), got shape {value.shape}")
        if not np.isfinite(value).all():
            return None
        return (value - self._camera_centre) * self._pixel_scale + self._model_centre


class ArmModelEstimator(PoseEstimator):
    """An estimator that infers each arm's state (:mod:`.layout`) from a :class:`PoseModel`.

    Subclasses implement :meth:`_infer_arm`: one side's subspace coordinates from its
    measurement ``y = H s + b + N(0, R)``.

    Parameters
    ----------
    model : PoseModel
    intrinsics : CameraIntrinsics, optional
        The measurements' camera (default: the model's).
    measurement_noise : float or (float, float, float)
        Pixel noise standard deviation of the head, neck and hand measurements (one value
        for all three), in the measurements' camera.
    **frames
        ``lost_after``, ``arm_lost_after`` of :class:`PoseEstimator`.
    """

    def __init__(
        self,
        model: PoseModel,
        intrinsics: CameraIntrinsics | None = None,
        *,
        measurement_noise: float | Sequence[float] = 10.0,
        **frames: float,
    ) -> None:
        super().__init__(model.intrinsics, intrinsics, **frames)
        self.model = model
        sigma = np.broadcast_to(np.asarray(measurement_noise, float), (3,))
        if not (np.isfinite(sigma).all() and (sigma > 0).all()):
            raise ValueError(f"measurement_noise must be positive, got {measurement_noise!r}")
        scale = np.repeat(sigma, 2) * np.tile(self._pixel_scale, 3)  # model-camera pixels
        subspace = model.subspace
        self._H = subspace.basis[MEASURED_ROWS]
        self._b = subspace.mean[MEASURED_ROWS]
        self._R = np.diag(scale**2) + subspace.residual[np.ix_(MEASURED_ROWS, MEASURED_ROWS)]
        self._jitter = 1e-6 * np.eye(len(MEASURED_ROWS))  # keeps H P H' invertible
        self._cache: dict[tuple[int, ...], tuple[np.ndarray, ...]] = {}
        self._columns = {side: canonical_columns(side) for side in SIDES}

    def _measurement(self, side: str, points: dict[str, np.ndarray | None]):
        """``y, H, b, R`` of one side (left mirrored), rows of unmeasured points dropped."""
        values, rows = [], []
        for slot, name in enumerate(("head", "neck", f"hand_{side}")):
            point = points[name]
            if point is None:
                continue
            if side != SIDES[0]:
                point = np.array([mirror_u(point[0], self.model_intrinsics.cx), point[1]])
            values.append(point)
            rows += [2 * slot, 2 * slot + 1]
        key = tuple(rows)
        if key not in self._cache:
            self._cache[key] = (self._H[rows], self._b[rows], self._R[np.ix_(rows, rows)])
        H, b, R = self._cache[key]
        y = np.concatenate(values) if values else np.zeros(0)
        return y, H, b, R

    def _estimate(self, dt, points):
        n = len(JOINTS)
        joints = np.zeros((n, 3))
        pixels = np.zeros((n, 2))
        counts = np.zeros(n)
        for side in SIDES:
            coordinates = self._infer_arm(side, dt, *self._measurement(side, points))
            arm_pixels, depth = from_state(
                self.model.subspace.reconstruct(coordinates), self.model.depth_scale
            )
            if side != SIDES[0]:
                arm_pixels = arm_pixels.copy()
                arm_pixels[:, 0] = mirror_u(arm_pixels[:, 0], self.model_intrinsics.cx)
            columns = self._columns[side]
            joints[columns] += self._reproject(arm_pixels, depth)
            pixels[columns] += arm_pixels
            counts[columns] += 1
        # head, neck and torso are in both arms' states: their mean
        return joints / counts[:, None], pixels / counts[:, None]

    def _infer_arm(self, side, dt, y, H, b, R) -> np.ndarray:
        raise NotImplementedError


class ThesisPoseEstimator(ArmModelEstimator):
    """The thesis's pose tracker: a mixture Kalman filter per arm (module docstring).

    Parameters
    ----------
    model : PoseModel
    intrinsics : CameraIntrinsics, optional
        The measurements' camera (default: the model's).
    particles : int
        Particles per arm (:data:`DEFAULT_PARTICLES`).
    readout : {"prior", "filter"}
        How each frame's pose is read from the filter. ``"filter"``: the particles' mixture
        mean, as the thesis does. ``"prior"`` (default): the filter's estimate of the
        *measured* joints (smoothed, and carried through drop-outs by the OU dynamics),
        then the unmeasured joints from the GMM prior given them, like
        :class:`.baselines.PriorOnlyEstimator` but on the filtered measurement. Why: a
        particle's unmeasured joints (elbow, depths) keep their past values through a
        change of mixture component and only relax to the new component's at the OU rate,
        over ~1 / (1 - g) = 25 frames; on the tuning people this lag cost more than the
        memory gave (``docs/tracker.md``, ``python -m bench.tracker_pose_bench --tuning``).
    random_state : int or numpy.random.Generator, optional
        Seeds the particles' draws.
    measurement_noise, lost_after, arm_lost_after
        As for :class:`ArmModelEstimator` and :class:`PoseEstimator`.

    Examples
    --------
    >>> from tracker.body import BodyMeasurement
    >>> from tracker.thesis import load_model
    >>> estimator = ThesisPoseEstimator(load_model(), random_state=0)  # doctest: +SKIP
    >>> pose = estimator.step(BodyMeasurement(0.0, head=np.array([320.0, 120.0])))  # doctest: +SKIP
    """

    def __init__(
        self,
        model: PoseModel,
        intrinsics: CameraIntrinsics | None = None,
        *,
        particles: int = DEFAULT_PARTICLES,
        readout: str = "prior",
        random_state: int | np.random.Generator | None = None,
        measurement_noise: float | Sequence[float] = 10.0,
        **frames: float,
    ) -> None:
        if readout not in READOUTS:
            raise ValueError(f"readout must be one of {READOUTS}, got {readout!r}")
        self.readout = readout
        rng = np.random.default_rng(random_state)
        self.filters = {side: MixtureKalmanFilter(model.motion, particles, rng) for side in SIDES}
        super().__init__(model, intrinsics, measurement_noise=measurement_noise, **frames)

    def _start(self) -> None:
        for arm_filter in self.filters.values():
            arm_filter.initialise()

    def _infer_arm(self, side, dt, y, H, b, R):
        arm_filter = self.filters[side]
        arm_filter.predict(dt)
        arm_filter.update(y, H, b, R)
        mean, covariance = arm_filter.estimate()
        if self.readout == "filter":
            return mean
        # the filtered measured joints as a measurement: mean H s + b, covariance H P H'
        H, b = self._H, self._b
        filtered = H @ mean + b
        spread = H @ covariance @ H.T + self._jitter
        return mixture_posterior(self.model.motion, filtered, H, b, spread)[0]


def make_estimator(
    intrinsics: CameraIntrinsics,
    model: str | Path | PoseModel | None = None,
    **options,
) -> ThesisPoseEstimator:
    """The thesis pose estimator for a camera: what ``pantomime track --backend thesis`` runs.

    Parameters
    ----------
    intrinsics : CameraIntrinsics
        The camera the front end's measurements come from.
    model : path, PoseModel or None
        A model file written by ``pantomime track train`` (None: the default path,
        :func:`.model.default_model_path`), or a model already loaded.
    **options
        Passed to :class:`ThesisPoseEstimator` (``particles``, ``measurement_noise``,
        ``readout``, ``lost_after``, ``arm_lost_after``); ``random_state`` defaults to 0
        so that a replay gives the same poses.

    Raises
    ------
    ModelFileError
        No model at the path (the message says to run ``pantomime track train``), or not
        a model of this version.
    """
    loaded = model if isinstance(model, PoseModel) else load_model(model)
    options.setdefault("random_state", 0)
    return ThesisPoseEstimator(loaded, intrinsics, **options)
