"""Training the pose model from recorded skeletons: priors, PCA, GMM by BIC, OU rates by ML.

:func:`train_model` runs the steps of :mod:`.priors` and :mod:`.mixture` and fits the
motion model of :mod:`.ou`:

1. every training frame becomes two right-arm poses in the person frame (both arms, the
   left mirrored); frames missing a joint are dropped;
2. **static poses** (every ``frame_stride``-th frame) are thinned to even coverage by
   Poisson disk subsampling (radius ``coverage_radius`` metres RMS per joint, mid-spine
   relative), then each kept pose is retargeted to ``views_per_pose`` random bodies, each
   seen by its own random virtual camera (at most ``max_states`` of these views, drawn at
   random, go on: EM's time grows with them);
3. the **PCA subspace** (``subspace_dim``) and the **GMM** (components by BIC over
   ``components``) are fitted to those states;
4. **consecutive pairs** (frames one period apart, at most ``max_pairs``, drawn at random)
   are retargeted and seen as pairs (one body and one camera per pair), projected into the
   subspace, and give each component's ML rate ``g_k`` (weighted by the GMM's
   responsibilities for the earlier pose) and the switching's ``stay``.

Defaults build the model from MSRC-12's training people in about a minute and a half on
one core (``bench/tracker_pose_bench.py`` measures it: 82 s); :meth:`TrainingConfig.small`
builds a rough one in seconds, for tests.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits  # scikit-learn's own dependency

from recogniser.track import JointTrack
from tracker.body import CameraIntrinsics

from .layout import ARM_JOINTS, DEFAULT_DEPTH_DISTANCE
from .mixture import fit_mixture_by_bic, fit_subspace
from .model import PoseModel
from .ou import OUMixture, fit_rate, fit_stay
from .priors import (
    BodyScales,
    arm_poses,
    person_frame,
    poisson_disk_subsample,
    project_arms,
    retarget,
)
from .projection import CameraSampler
from .split import TRAIN_SUBJECTS, load_msrc12_subjects

_TORSO = ARM_JOINTS.index("torso")


@dataclass(frozen=True)
class TrainingConfig:
    """How :func:`train_model` builds a model (module docstring for each step)."""

    subspace_dim: int = 12
    components: tuple[int, ...] = (5, 10, 15, 20, 25, 30, 35)
    frame_stride: int = 2
    coverage_radius: float = 0.03
    views_per_pose: int = 3
    max_states: int = 40_000
    max_pairs: int = 60_000
    max_iter: int = 100
    cameras: CameraSampler = field(default_factory=CameraSampler)
    scales: BodyScales = field(default_factory=BodyScales)
    intrinsics: CameraIntrinsics = field(default_factory=CameraIntrinsics)
    depth_distance: float = DEFAULT_DEPTH_DISTANCE

    @classmethod
    def small(cls) -> TrainingConfig:
        """A rough model in seconds (tests, smoke runs): few components, few samples."""
        return cls(
            components=(2, 4),
            frame_stride=4,
            coverage_radius=0.05,
            views_per_pose=1,
            max_states=5000,
            max_pairs=4000,
            max_iter=50,
        )


def train_model(
    data: str | Path | Sequence[JointTrack],
    config: TrainingConfig | None = None,
    *,
    random_state: int = 0,
    subjects: Sequence[str] = TRAIN_SUBJECTS,
    limit_per_subject: int | None = None,
    log: Callable[[str], None] | None = None,
) -> PoseModel:
    """Build a pose model.

    Parameters
    ----------
    data : path or sequence of JointTrack
        The MSRC-12 folder (its ``subjects`` are loaded, :mod:`.split`), or tracks with
        the canonical joints (any 30 Hz-ish skeleton recordings).
    config : TrainingConfig, optional
    random_state : int
        Seeds every random choice (subsampling order, bodies, cameras, EM initialisation).
    subjects, limit_per_subject
        With a folder: whose sequences, and at most how many each.
    log : callable, optional
        Receives one line per step (the CLI prints them).

    Returns
    -------
    PoseModel
        With ``info`` recording the subjects, the settings, the BIC of every count tried,
        the sample counts and the seconds taken.
    """
    # One thread: EM on 12-dimensional points gains nothing from BLAS threads and loses
    # tenfold when the cores are shared (a 26k-point, 35-component fit: 3.3 s on one
    # thread, 33 s on two, on this 2-core machine with other work running).
    with threadpool_limits(limits=1):
        return _train(
            data, config or TrainingConfig(), random_state, subjects, limit_per_subject, log
        )


def _train(data, config, random_state, subjects, limit_per_subject, log) -> PoseModel:
    say = log or (lambda line: None)
    started = time.perf_counter()
    rng = np.random.default_rng(random_state)
    if isinstance(data, str | Path):
        tracks = load_msrc12_subjects(data, subjects, limit_per_subject=limit_per_subject)
    else:
        tracks = list(data)
    if not tracks:
        raise ValueError("no training tracks")
    say(f"{len(tracks)} sequences, {sum(t.n_frames for t in tracks)} frames")

    statics, pairs, period = _arm_samples(tracks, config.frame_stride)
    say(f"{len(statics)} arm poses, {len(pairs)} consecutive pairs at {1 / period:.1f} Hz")

    relative = (statics - statics[:, _TORSO : _TORSO + 1]).reshape(len(statics), -1)
    radius = config.coverage_radius * np.sqrt(len(ARM_JOINTS))  # RMS per joint -> Euclidean
    kept = statics[poisson_disk_subsample(relative, radius, rng)]
    say(f"{len(kept)} poses after Poisson disk subsampling at {config.coverage_radius} m")

    K = config.intrinsics.matrix
    depth_scale = config.intrinsics.fx / config.depth_distance
    image = (config.intrinsics.width, config.intrinsics.height)
    views = np.repeat(kept, config.views_per_pose, axis=0)
    views = retarget(views, config.scales.sample(len(views), rng))
    (states,) = project_arms(views, K, depth_scale, config.cameras, rng, image_size=image)
    if len(states) > config.max_states:  # EM's cost grows with the states; coverage is kept
        states = states[rng.choice(len(states), config.max_states, replace=False)]
    subspace = fit_subspace(states, config.subspace_dim)
    coordinates = subspace.project(states)
    say(
        f"{len(states)} training states; PCA {subspace.dim} of {states.shape[1]} dimensions "
        f"keeps {100 * subspace.explained:.2f} % of the variance"
    )

    mixture, bic = fit_mixture_by_bic(
        coordinates, config.components, random_state=random_state, max_iter=config.max_iter
    )
    say(f"GMM: {mixture.n_components} components by BIC ({_bic_line(bic)})")

    if len(pairs) > config.max_pairs:
        pairs = pairs[rng.choice(len(pairs), config.max_pairs, replace=False)]
    scales = config.scales.sample(len(pairs), rng)
    before, after = retarget(pairs[:, 0], scales), retarget(pairs[:, 1], scales)
    first, (second,) = project_arms(
        before, K, depth_scale, config.cameras, rng, image_size=image, extra=after[None]
    )
    first, second = subspace.project(first), subspace.project(second)
    responsibilities = mixture.predict_proba(first)
    rates = _fit_rates(first, second, mixture, responsibilities)
    stay = fit_stay(responsibilities.argmax(axis=1), mixture.predict(second), mixture.weights_)
    say(
        f"OU rates g in [{rates.min():.3f}, {rates.max():.3f}] (median {np.median(rates):.3f}) "
        f"from {len(first)} pairs; stay {stay:.4f} per frame"
    )
    motion = OUMixture(
        mixture.weights_.copy(),
        mixture.means_.copy(),
        mixture.covariances_.copy(),
        rates,
        stay,
        period,
    )
    seconds = time.perf_counter() - started
    say(f"trained in {seconds:.0f} s")
    info = {
        "subjects": sorted({t.subject for t in tracks if t.subject}),
        "sequences": len(tracks),
        "random_state": random_state,
        "config": _config_dict(config),
        "bic": {str(k): v for k, v in bic.items()},
        "n_components": mixture.n_components,
        "arm_poses": len(statics),
        "covered_poses": len(kept),
        "training_states": len(states),
        "pairs": len(first),
        "explained_variance": subspace.explained,
        "training_seconds": seconds,
    }
    return PoseModel(config.intrinsics, depth_scale, subspace, motion, info)


def _arm_samples(tracks: Sequence[JointTrack], stride: int):
    """Static arm poses ``(n, 7, 3)``, consecutive pairs ``(m, 2, 7, 3)`` and the frame period."""
    periods = [np.median(np.diff(t.times)) for t in tracks if t.n_frames > 1]
    if not periods:
        raise ValueError("training tracks need at least two frames")
    period = float(np.median(periods))
    statics, pairs = [], []
    for track in tracks:
        arms = arm_poses(person_frame(track.positions))  # (2, T, 7, 3)
        complete = np.isfinite(arms).all(axis=(2, 3))  # (2, T)
        for side in range(2):
            frames = np.flatnonzero(complete[side])
            statics.append(arms[side, frames[frames % stride == 0]])
            step = np.diff(track.times)
            ok = complete[side, :-1] & complete[side, 1:] & (step < 1.5 * period)
            index = np.flatnonzero(ok)
            pairs.append(np.stack([arms[side, index], arms[side, index + 1]], axis=1))
    return np.concatenate(statics), np.concatenate(pairs), period


def _fit_rates(first, second, mixture, responsibilities) -> np.ndarray:
    rates = np.full(mixture.n_components, np.nan)
    for k in range(mixture.n_components):
        weight = responsibilities[:, k]
        if weight.sum() > 1.0:  # at least one pair's worth of evidence
            rates[k] = fit_rate(first, second, mixture.means_[k], mixture.covariances_[k], weight)
    if np.isnan(rates).all():
        raise ValueError("no component has consecutive pairs to fit its rate")
    # a component no pair reaches moves at the typical rate
    rates[np.isnan(rates)] = np.nanmedian(rates)
    return rates


def _bic_line(bic: dict[int, float]) -> str:
    return ", ".join(f"{k}: {v:.4g}" for k, v in sorted(bic.items()))


def _config_dict(config: TrainingConfig) -> dict:
    out = asdict(config)
    out["intrinsics"] = asdict(config.intrinsics)
    return out
