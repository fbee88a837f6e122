"""The thesis pose model on held-out MSRC-12 people: 3D error per joint, and the pose step's cost.

Protocol (all in one run, every method on the same measurements):

* **Model**: :func:`tracker.thesis.train_model` on the training people p01-p15
  (:mod:`tracker.thesis.split`), default :class:`~tracker.thesis.TrainingConfig`, seed 0;
  its wall time is reported. The constant-velocity baseline's constants come from the same
  people (:func:`tracker.thesis.baselines.fit_constant_velocity`).
* **Test**: every sequence of the held-out people p16-p30, its first ``FRAMES`` frames
  (10 s), seen two ways: by one random virtual camera per sequence drawn from the
  training ranges (seed ``TEST_SEED + i``, a seed no choice was made on), and from where
  the Kinect recorded it (the author's setting: the sensor's own camera). Head, neck and
  hands become pixels with 4 px noise, 10 % of frames without each hand and 2 % without
  the face in gaps of 1-10 frames, and no hand when it is outside the picture
  (:mod:`tracker.thesis.simulate`); every estimator is told the 4 px.
* **Methods**: the thesis filter (100 particles per arm) with its default readout
  (``prior``) and with the thesis's own (``filter``); the GMM prior without dynamics; a
  constant-velocity Kalman filter on the measured points (:mod:`tracker.thesis.baselines`).
* **Error**: Euclidean distance to the true joint in cm, averaged over the frames where
  the method reports the joint (a hand unseen for over a second is not reported), both in
  the camera frame ("absolute") and after moving both skeletons so their necks coincide
  ("neck-relative": what the recogniser sees, which measures hands from the body).
* **Cost**: milliseconds per frame of ``step`` (measurement in, BodyPose out) on one
  thread, median of 5 runs over the same 1200 frames, at several particle counts, with
  the ratio to the constant-velocity baseline.

Run: ``python -m bench.tracker_pose_bench [--quick]`` (``--quick``: a smaller model and one
sequence per test person). ``--tuning`` instead fits on p01-p10 and tests on p11-p15: the
split the readout and the cap on EM's states were chosen on.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
import time
import warnings
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from recogniser.joints import JOINTS
from recogniser.track import JointTrack
from tracker.thesis import ThesisPoseEstimator, TrainingConfig, train_model
from tracker.thesis.baselines import (
    ConstantVelocityEstimator,
    PriorOnlyEstimator,
    fit_constant_velocity,
)
from tracker.thesis.model import PoseModel
from tracker.thesis.simulate import (
    MeasurementNoise,
    recorded_view,
    simulate_measurements,
    view_sequence,
)
from tracker.thesis.split import (
    TEST_SUBJECTS,
    TRAIN_SUBJECTS,
    TUNING_CHECK,
    TUNING_FIT,
    load_msrc12_subjects,
)

COMMAND = "python -m bench.tracker_pose_bench"
DATA = Path(
    os.environ.get(
        "PANTOMIME_SHARED_DATA", Path(__file__).resolve().parent.parent.parent / "shared" / "data"
    )
)
FRAMES = 300
TEST_SEED = 2000
NOISE = MeasurementNoise()
PARTICLE_COUNTS = (25, 50, 100, 200, 500)
GROUPS: dict[str, tuple[str, ...]] = {
    "head": ("head",),
    "neck": ("neck",),
    "shoulders": ("shoulder_left", "shoulder_right"),
    "elbows": ("elbow_left", "elbow_right"),
    "hands": ("hand_left", "hand_right"),
}
_NECK = JOINTS.index("neck")


def _row(quantity: str, value, unit: str, command: str = COMMAND) -> dict:
    if isinstance(value, float):
        value = round(value, 3)
    return {"quantity": quantity, "value": value, "unit": unit, "command": command}


def methods(model: PoseModel, cv_model) -> dict[str, Callable[[int], object]]:
    """Name -> a factory of a fresh estimator for sequence ``i``."""
    sigma = NOISE.sigma
    return {
        "thesis filter": lambda i: ThesisPoseEstimator(
            model, random_state=i, measurement_noise=sigma
        ),
        "thesis filter, thesis readout": lambda i: ThesisPoseEstimator(
            model, random_state=i, measurement_noise=sigma, readout="filter"
        ),
        "GMM prior without dynamics": lambda i: PriorOnlyEstimator(model, measurement_noise=sigma),
        "constant-velocity Kalman": lambda i: ConstantVelocityEstimator(
            cv_model, model.intrinsics, measurement_noise=sigma
        ),
    }


def test_sequences(model: PoseModel, tracks: Sequence[JointTrack], view: str, frames: int):
    """(measurements, true joints) per track, for ``view`` in {"virtual", "kinect"}."""
    out = []
    for i, track in enumerate(tracks):
        rng = np.random.default_rng(TEST_SEED + i)
        if view == "virtual":
            viewed = view_sequence(track, model.intrinsics, TrainingConfig().cameras, rng)
        else:
            viewed = recorded_view(track, model.intrinsics)
        measurements = simulate_measurements(viewed, model.intrinsics, NOISE, rng)[:frames]
        out.append((measurements, viewed.joints[:frames]))
    return out


def joint_errors(factory, sequences) -> tuple[np.ndarray, np.ndarray]:
    """Absolute and neck-relative errors (m) ``(frames, len(JOINTS))``, NaN where unreported."""
    absolute, relative = [], []
    for i, (measurements, truth) in enumerate(sequences):
        estimator = factory(i)
        joints = np.stack([estimator.step(m).joints for m in measurements])
        absolute.append(np.linalg.norm(joints - truth, axis=2))
        moved = (joints - joints[:, _NECK : _NECK + 1]) - (truth - truth[:, _NECK : _NECK + 1])
        relative.append(np.linalg.norm(moved, axis=2))
    return np.concatenate(absolute), np.concatenate(relative)


def _group_mean(errors: np.ndarray, group: tuple[str, ...]) -> float:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return float(100 * np.nanmean(errors[:, [JOINTS.index(j) for j in group]]))


def accuracy_rows(model, cv_model, tracks, frames, command) -> list[dict]:
    rows = []
    for view in ("virtual", "kinect"):
        sequences = test_sequences(model, tracks, view, frames)
        n = sum(len(m) for m, _ in sequences)
        where = "random virtual cameras" if view == "virtual" else "the Kinect's own view"
        hands = [np.isfinite(m.hand_right).all() for ms, _ in sequences for m in ms]
        rows.append(_row(f"test frames, {where}", n, "frames", command))
        rows.append(
            _row(f"right hand measured, {where}", 100 * float(np.mean(hands)), "%", command)
        )
        for name, factory in methods(model, cv_model).items():
            absolute, relative = joint_errors(factory, sequences)
            for group, joints in GROUPS.items():
                value = f"{_group_mean(absolute, joints):.1f} / {_group_mean(relative, joints):.1f}"
                if group == "neck":
                    value = f"{_group_mean(absolute, joints):.1f} / -"
                rows.append(
                    _row(
                        f"{where}: {name}, {group}",
                        value,
                        "cm absolute / neck-relative",
                        command,
                    )
                )
            print(f"  {where}: {name} done", file=sys.stderr, flush=True)
    return rows


def timing_rows(model, cv_model, tracks, command) -> list[dict]:
    """Per-frame cost of ``step`` on one thread, median of 5 runs over the same frames."""
    from threadpoolctl import threadpool_limits

    sequences = test_sequences(model, tracks[:4], "virtual", FRAMES)
    frames = [m for ms, _ in sequences for m in ms]

    truth = np.concatenate([joints for _, joints in sequences])

    def per_frame(factory) -> tuple[float, np.ndarray]:
        """Median ms per frame, and the first run's neck-relative errors (m)."""
        costs, errors = [], None
        for repeat in range(5):
            estimator = factory(repeat)
            poses = []
            start = time.perf_counter()
            for measurement in frames:
                poses.append(estimator.step(measurement))
            costs.append((time.perf_counter() - start) / len(frames) * 1e3)
            if errors is None:
                joints = np.stack([pose.joints for pose in poses])
                moved = (joints - joints[:, _NECK : _NECK + 1]) - (
                    truth - truth[:, _NECK : _NECK + 1]
                )
                errors = np.linalg.norm(moved, axis=2)
        assert errors is not None
        return float(np.median(costs)), errors

    sigma = NOISE.sigma
    rows = []
    with threadpool_limits(1):
        cv, _ = per_frame(lambda i: ConstantVelocityEstimator(cv_model, model.intrinsics))
        prior, _ = per_frame(lambda i: PriorOnlyEstimator(model, measurement_noise=sigma))
        rows.append(_row("step cost, constant-velocity Kalman (peer)", cv, "ms/frame", command))
        rows.append(_row("step cost, GMM prior without dynamics", prior, "ms/frame", command))
        for particles in PARTICLE_COUNTS:
            cost, errors = per_frame(
                lambda i, p=particles: ThesisPoseEstimator(
                    model, particles=p, random_state=i, measurement_noise=sigma
                )
            )
            label = f"step cost, thesis filter, {particles} particles per arm"
            rows.append(_row(label, cost, "ms/frame", command))
            rows.append(_row(f"{label} / constant-velocity", cost / cv, "x", command))
            error = f"{_group_mean(errors, GROUPS['elbows']):.1f} / "
            error += f"{_group_mean(errors, GROUPS['hands']):.1f}"
            rows.append(
                _row(
                    f"timed frames: thesis filter, {particles} particles, elbows / hands",
                    error,
                    "cm neck-relative",
                    command,
                )
            )
    rows.append(_row("frames timed per run", len(frames), "frames", command))
    return rows


def model_rows(model: PoseModel, seconds: float, command: str) -> list[dict]:
    info = model.info
    rates = model.motion.rates
    return [
        _row("training time (MSRC-12 training people, one process)", seconds, "s", command),
        _row("training sequences", info["sequences"], "sequences", command),
        _row("poses after Poisson disk coverage", info["covered_poses"], "poses", command),
        _row("training states (retargeted, virtual cameras)", info["training_states"], "", command),
        _row(
            f"PCA variance kept ({model.subspace.dim} of 21 dimensions)",
            100 * info["explained_variance"],
            "%",
            command,
        ),
        _row("GMM components chosen by BIC", info["n_components"], "", command),
        _row(
            "OU rates g, min / median / max",
            f"{rates.min():.3f} / {np.median(rates):.3f} / {rates.max():.3f}",
            "per frame",
            command,
        ),
        _row("indicator stay probability", model.motion.stay, "per frame", command),
    ]


def run(fit_subjects, test_subjects, config, per_subject, frames, command) -> list[dict]:
    train = load_msrc12_subjects(DATA / "MSRC12", fit_subjects)
    started = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # EM's convergence warnings on small components
        model = train_model(train, config, random_state=0)
    seconds = time.perf_counter() - started
    cv_model = fit_constant_velocity(
        train, model.intrinsics, config.cameras, np.random.default_rng(1)
    )
    tests = load_msrc12_subjects(DATA / "MSRC12", test_subjects, limit_per_subject=per_subject)
    rows = model_rows(model, seconds, command)
    rows += accuracy_rows(model, cv_model, tests, frames, command)
    rows += timing_rows(model, cv_model, tests, command)
    return rows


def measure(quick: bool = False) -> list[dict]:
    if quick:
        config = dataclasses.replace(TrainingConfig(), components=(10, 20), views_per_pose=1)
        return run(TRAIN_SUBJECTS, TEST_SUBJECTS, config, 1, 150, COMMAND + " --quick")
    return run(TRAIN_SUBJECTS, TEST_SUBJECTS, TrainingConfig(), None, FRAMES, COMMAND)


def tuning(dim: int | None = None, components: tuple[int, ...] | None = None) -> list[dict]:
    """The tuning split (fit p01-p10, check p11-p15), optionally with another subspace
    dimension or component range."""
    config, command = TrainingConfig(), COMMAND + " --tuning"
    if dim is not None:
        config, command = dataclasses.replace(config, subspace_dim=dim), command + f" --dim {dim}"
    if components is not None:
        config = dataclasses.replace(config, components=components)
        command += " --components " + ",".join(str(k) for k in components)
    return run(TUNING_FIT, TUNING_CHECK, config, None, FRAMES, command)


def main() -> int:
    from bench import table

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--tuning", action="store_true", help="fit p01-p10, test p11-p15")
    parser.add_argument("--dim", type=int, help="with --tuning: PCA dimensions")
    parser.add_argument("--components", help="with --tuning: GMM counts tried, e.g. 35,70")
    args = parser.parse_args()
    if args.tuning:
        counts = tuple(int(k) for k in args.components.split(",")) if args.components else None
        rows = tuning(args.dim, counts)
    else:
        rows = measure(quick=args.quick)
    print(table(rows), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
