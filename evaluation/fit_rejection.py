"""``python -m evaluation.fit_rejection``: fit the learnt rejection of non-mimes and choose its
threshold, with positives made from the robot's flights and tuning data only.

Data (tuning parts only, :mod:`evaluation.splits`)
* **positives: flight-mimes** (:mod:`evaluation.flight_mimes`): people tracing library flights
  with one hand, sessions seeded 100-399 (1,500 mimes), between everyday acts. The flights
  traced are a draw of the synthetic library the classifier was not fitted on
  (``synthetic_behaviours(random_state=1)``; the classifier's is seed 0): a person's mime is
  never one of the library's own flights. No drawing of a human mime is among the positives:
  neither the people generator's strokes nor our scripted person.
* **negatives**: the everyday motion between the flight-mimes; the people generator's
  everyday sessions, seeds 100-199 (60 s each); shapes drawn in the air that are not circles
  (:mod:`evaluation.drawn_shapes`, seeds 100-199), as negatives of the behaviours whose
  flights are planar figures only (the circle: a tick or a triangle must not be one; their
  straight parts are strokes, which mimed are take-offs, lands and summons); the real
  tuning parts: MSR Action3D
  s01-s02 (the 19 actions other than a09, with *draw x* and *draw tick*), MSRC-12 p01-p15,
  UTKinect s01-s05. Real mimes (the MSR a09 circles of s01-s02) are **not** fitted on unless
  ``--real-weight`` is given: a behaviour added to the library has no real mimes either.
* **curve** (to choose the threshold): flight-mime sessions seeded 0-39, everyday and
  shapes sessions seeded 0-39 (none fitted on), the real tuning circles, and the real tuning
  everyday motion, each subject scored by trees fitted without its fold (three folds by
  subject), so the curve says what the rejection does on people it has not seen.

Windows are recorded through the service's path (:func:`evaluation.windows.record`) and
labelled from the ground truth (:func:`evaluation.windows.label_candidates`). One boosted
tree ensemble per leading behaviour is fitted with per-behaviour balanced weights
(:class:`recogniser.rejection.MimeRejection`). The threshold is the point of the
cross-validated tuning curve that commands the most mimes (flight-mimes and real tuning
circles) while the real everyday motion gets at most ``--motion`` false motion commands and
``--hover`` false hovers an hour and at most ``--wrong`` of the mimes get a wrong behaviour.
``--write`` stores the trees fitted on all of the fit data, with the threshold, the command
and a summary of the fit, in ``recogniser/data/rejection.json`` (:func:`recogniser.rejection.
load`).

``--cache FILE`` keeps the recorded windows (a pickle) so a refit does not record again: it
must be made again whenever the stream's front end or the library changes.
"""

from __future__ import annotations

import argparse
import pickle
import sys
import time
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path

import numpy as np

from contract.fitted import save_rejection, shipped_path
from recogniser.config import RecogniserConfig
from recogniser.flight_shape import FlightShape
from recogniser.model import BehaviourModel
from recogniser.rejection import MimeRejection
from recogniser.synthetic_flights import synthetic_behaviours
from recogniser.track import JointTrack

from . import cases, operating_curve
from .cases import Case
from .mimes import shared_data
from .splits import Part, tuning_seeds
from .windows import Recording, record

COMMAND = "python -m evaluation.fit_rejection"
PARAMETERS = shipped_path()
TRACED_LIBRARY_SEED = 1
FIT_FLIGHT_SEEDS = range(100, 400)
FIT_EVERYDAY_SEEDS = range(100, 200)
FIT_SHAPES_SEEDS = range(100, 200)
CURVE_SEEDS = range(0, 40)
FIT_FLIGHTS, FIT_EVERYDAY, FIT_SHAPES = "fit flights", "fit everyday", "fit shapes"
FLIGHTS, EVERYDAY, SHAPES = "flights", "everyday", "shapes"
REAL_MIMES = "real mimes"
REAL_EVERYDAY = "real everyday"
FIT_GROUPS = (FIT_FLIGHTS, FIT_EVERYDAY, FIT_SHAPES, REAL_MIMES, REAL_EVERYDAY)
FOLDS = 3
PROBES = 8


def traced_library() -> list[JointTrack]:
    """The flights the positives trace: a draw of the synthetic library the classifier
    (seed 0) was not fitted on."""
    return synthetic_behaviours(random_state=TRACED_LIBRARY_SEED)


def tuning_cases(data: Path, traced: Sequence[JointTrack]) -> Iterator[tuple[str, Case]]:
    """(group, case) for every tuning recording (module docstring)."""
    from . import people

    for case in cases.flight_mimes(FIT_FLIGHT_SEEDS, traced):
        yield FIT_FLIGHTS, case
    for seed in tuning_seeds(FIT_EVERYDAY_SEEDS):
        yield FIT_EVERYDAY, cases.session_case(f"everyday:{seed}", people.everyday_session(seed))
    for case in cases.drawn_shapes(FIT_SHAPES_SEEDS):
        yield FIT_SHAPES, case
    for case in cases.flight_mimes(CURVE_SEEDS, traced):
        yield FLIGHTS, case
    for seed in tuning_seeds(CURVE_SEEDS):
        yield EVERYDAY, cases.session_case(f"everyday:{seed}", people.everyday_session(seed))
    for case in cases.drawn_shapes(CURVE_SEEDS):
        yield SHAPES, case
    for case in cases.msr_action3d(data, Part.TUNING, circles=True):
        yield REAL_MIMES, case
    for case in cases.msr_action3d(data, Part.TUNING, circles=False):
        yield REAL_EVERYDAY, case
    for case in cases.msrc12(data, Part.TUNING):
        yield REAL_EVERYDAY, case
    for case in cases.utkinect(data, Part.TUNING):
        yield REAL_EVERYDAY, case


def record_groups(
    items: Iterator[tuple[str, Case]], model: BehaviourModel, config: RecogniserConfig
) -> dict[str, list[Recording]]:
    groups: dict[str, list[Recording]] = {}
    started = time.perf_counter()
    for k, (group, case) in enumerate(items):
        groups.setdefault(group, []).append(record(case, model, config))
        if k % 50 == 0:
            print(f"recorded {k + 1} ({time.perf_counter() - started:.0f} s)", file=sys.stderr)
    return groups


def fold_of(recording: Recording) -> int:
    """The cross-validation fold of a real tuning recording: by subject number."""
    subject = recording.case.track.subject or "0"
    return int("".join(ch for ch in subject if ch.isdigit()) or 0) % FOLDS


def training_set(
    groups: Mapping[str, Sequence[Recording]],
    model: BehaviourModel,
    real_weight: float,
    leave_out: int | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Features, leaders, labels and balanced weights of every labelled candidate of the fit
    data (the real parts without fold ``leave_out``; the real mimes only if ``real_weight``;
    drawn shapes only where a planar behaviour leads)."""
    classes = model.classes
    planar = model.shaped(FlightShape.PLANAR)
    features, leaders, labels, weights = [], [], [], []
    for group in FIT_GROUPS:
        if group == REAL_MIMES and real_weight <= 0:
            continue
        for recording in groups.get(group, ()):
            if group in (REAL_MIMES, REAL_EVERYDAY) and fold_of(recording) == leave_out:
                continue
            for hop, hop_labels in zip(recording.hops, recording.labels, strict=True):
                for candidate, label in zip(hop.candidates, hop_labels, strict=True):
                    if label < 0 or (group == FIT_SHAPES and candidate.leader not in planar):
                        continue
                    features.append(candidate.features)
                    leaders.append(classes[candidate.leader])
                    labels.append(bool(label))
                    weights.append(real_weight if group == REAL_MIMES and label else 1.0)
    leaders_, labels_ = np.array(leaders), np.array(labels)
    return np.array(features), leaders_, labels_, balanced(leaders_, labels_, np.array(weights))


def balanced(leaders: np.ndarray, labels: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Weights scaled so that, per behaviour, mimes and non-mimes weigh the same in all."""
    out = weights.astype(float).copy()
    for behaviour in np.unique(leaders):
        for value in (True, False):
            rows = (leaders == behaviour) & (labels == value)
            total = out[rows].sum()
            if total > 0:
                out[rows] *= 0.5 * len(out[leaders == behaviour]) / total
    return out


def fit(
    groups: Mapping[str, Sequence[Recording]],
    model: BehaviourModel,
    real_weight: float,
    n_trees: int,
    leave_out: int | None = None,
) -> MimeRejection:
    X, leaders, labels, weights = training_set(groups, model, real_weight, leave_out)
    return MimeRejection.fit(X, list(leaders), labels, weights, n_trees=n_trees)


def curve_groups(
    groups: Mapping[str, Sequence[Recording]], fold: int | None = None
) -> dict[str, list[Recording]]:
    """The curve's recordings by :data:`evaluation.operating_curve.GROUPS` (generated mimes
    are the flight-mimes, generated everyday motion the everyday and shapes sessions); with
    ``fold``, that fold's share (the real parts by subject, the generated ones by turn)."""

    def share(recordings: Sequence[Recording], real: bool) -> list[Recording]:
        if fold is None:
            return list(recordings)
        if real:
            return [r for r in recordings if fold_of(r) == fold]
        return list(recordings[fold::FOLDS])

    return {
        "mimes": share(groups.get(FLIGHTS, ()), False),
        "everyday": share([*groups.get(EVERYDAY, ()), *groups.get(SHAPES, ())], False),
        "real mimes": share(groups.get(REAL_MIMES, ()), True),
        "real everyday": share(groups.get(REAL_EVERYDAY, ()), True),
    }


def cross_validated_curve(
    groups: Mapping[str, Sequence[Recording]],
    model: BehaviourModel,
    config: RecogniserConfig,
    real_weight: float,
    n_trees: int,
    thresholds: Sequence[float],
) -> list[operating_curve.Point]:
    """The tuning curve: each real subject scored by the model fitted without its fold; the
    generated curve seeds (never fitted on) split among the folds' models."""
    per_fold = []
    for fold in range(FOLDS):
        rejection = fit(groups, model, real_weight, n_trees, leave_out=fold)
        held_out = curve_groups(groups, fold)
        per_fold.append(operating_curve.sweep(held_out, model, config, rejection, thresholds))
        print(f"fold {fold} swept", file=sys.stderr)
    return [operating_curve.merge(points) for points in zip(*per_fold, strict=True)]


def probes(
    groups: Mapping[str, Sequence[Recording]], classes: Sequence[str], n: int = PROBES
) -> tuple[np.ndarray, list[str]]:
    """A few fitted windows (the first two candidates of each fit group) whose probabilities
    the parameters file keeps, for its loader to check."""
    found = []
    for group in FIT_GROUPS:
        candidates = (c for r in groups.get(group, ()) for hop in r.hops for c in hop.candidates)
        for _, candidate in zip(range(2), candidates, strict=False):
            found.append(candidate)
    found = found[:n]
    return np.array([c.features for c in found]), [classes[c.leader] for c in found]


def summary(groups: Mapping[str, Sequence[Recording]], chosen: operating_curve.Point, args) -> dict:
    """What the fit saw (recordings and labelled windows per group) and chose."""
    seen = {}
    for group, recordings in groups.items():
        labels = [lab for r in recordings for hop in r.labels for lab in hop]
        seen[group] = {
            "recordings": len(recordings),
            "mime windows": int(sum(1 for lab in labels if lab == 1)),
            "other windows": int(sum(1 for lab in labels if lab == 0)),
        }
    mimes, real = chosen.summary("mimes"), chosen.summary("real mimes")
    everyday = chosen.summary("real everyday")
    return {
        "groups": seen,
        "limits": {
            "motion_per_hour": args.motion,
            "hover_per_hour": args.hover,
            "wrong": args.wrong,
        },
        "chosen": {
            "threshold": chosen.threshold,
            "flight-mimes commanded": f"{mimes.hits}/{mimes.mimes}",
            "real tuning circles commanded": f"{real.hits}/{real.mimes}",
            "wrong": mimes.wrong + real.wrong,
            "real false motion per hour": round(everyday.false_motion_per_hour, 2),
            "real false hover per hour": round(everyday.false_hover_per_hour, 2),
        },
    }


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--real-weight", type=float, default=0.0)
    parser.add_argument("--trees", type=int, default=300)
    parser.add_argument("--motion", type=float, default=0.5, help="false motion /h allowed")
    parser.add_argument("--hover", type=float, default=3.0, help="false hovers /h allowed")
    parser.add_argument(
        "--wrong",
        type=float,
        default=0.01,
        help="wrong behaviours allowed, a fraction of the mimes",
    )
    parser.add_argument("--cache", type=Path)
    parser.add_argument("--write", action="store_true")
    args = parser.parse_args(argv)
    from service.library import train

    model, config = train(rejection=None)
    groups: dict[str, list[Recording]] = {}
    if args.cache is not None and args.cache.exists():
        groups = pickle.loads(args.cache.read_bytes())
    # Record what the cache lacks (a group added since it was written).
    missing = (
        item for item in tuning_cases(shared_data(), traced_library()) if item[0] not in groups
    )
    new = record_groups(missing, model, config)
    if new:
        groups.update(new)
        if args.cache is not None:
            args.cache.write_bytes(pickle.dumps(groups))
    points = cross_validated_curve(
        groups, model, config, args.real_weight, args.trees, operating_curve.THRESHOLDS
    )
    chosen = operating_curve.choose(points, args.motion, args.hover, args.wrong)
    print(operating_curve.table(points, chosen))
    print(f"\nchosen threshold {chosen.threshold}")
    if args.write:
        flags = [a for a in (argv if argv is not None else sys.argv[1:]) if a != "--write"]
        if args.cache is not None:
            flags = [a for a in flags if a not in ("--cache", str(args.cache))]
        command = " ".join([COMMAND, *flags, "--write"])
        rejection = fit(groups, model, args.real_weight, args.trees)
        rejection = rejection.with_threshold(
            chosen.threshold, command, summary(groups, chosen, args)
        )
        features, leaders = probes(groups, model.classes)
        save_rejection(rejection, PARAMETERS, features, leaders)
        print(f"wrote {PARAMETERS}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
