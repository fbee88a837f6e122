"""``python -m evaluation.fit_rejection``: fit the learnt rejection of non-mimes and choose its
threshold, on tuning data only.

Data (tuning parts only, :mod:`evaluation.splits`)
* **fit**: the people generator's mime sessions, tuning seeds 100-299 (1000 mimes; the
  everyday motion between them counts as everyday motion), seeds 300-399 drawn with the
  wider stroke ranges :data:`evaluation.strokes.WIDE` (bigger, higher, further out, as the
  real tuning circles were drawn), everyday sessions, seeds 100-199 (60 s each), and our
  scripted person, seeds 100-159 (the tests' and the evaluation's are 0-19); the real tuning
  parts: MSR Action3D s01-s02 (the a09 circles as mimes, weighted ``--real-weight`` times:
  six takes against a thousand generated mimes; the other actions as everyday motion),
  MSRC-12 p01-p15, UTKinect s01-s05.
* **curve**: the generator's tuning seeds 0-39 (mime and everyday sessions, the rows the
  evaluation reports as tuning), never fitted on; and the real tuning parts, each subject
  scored by a model fitted without that subject (three folds by subject), so the curve says
  what the rejection does on people it has not seen.

Windows are recorded through the service's path (:func:`evaluation.windows.record`) and
labelled from the ground truth (:func:`evaluation.windows.label_candidates`). One boosted
tree ensemble per leading behaviour is fitted with per-behaviour balanced weights
(:class:`recogniser.rejection.MimeRejection`). The threshold is the point of the
cross-validated tuning curve that commands the most mimes while the real everyday motion
gets at most ``--motion`` false motion commands and ``--hover`` false hovers an hour (half
the targets of issue 10: 1 and 6) and at most ``--wrong`` of the mimes (1 %, issue 10's
target) get a wrong behaviour: a wrong command flies the drone somewhere nobody asked.
``--write`` stores the trees fitted on all of the fit data, and the threshold, in
``recogniser/rejection_parameters.py``.

``--cache FILE`` keeps the recorded windows (a pickle) so a refit does not record again: it
must be made again whenever the stream's front end changes.
"""

from __future__ import annotations

import argparse
import pickle
import pprint
import sys
import time
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path

import numpy as np

from recogniser.config import RecogniserConfig
from recogniser.model import BehaviourModel
from recogniser.rejection import MimeRejection

from . import cases, operating_curve, strokes
from .cases import Case
from .mimes import shared_data
from .splits import Part, tuning_seeds
from .windows import Recording, record

COMMAND = "python -m evaluation.fit_rejection"
PARAMETERS = Path(__file__).resolve().parent.parent / "recogniser" / "rejection_parameters.py"
FIT_MIME_SEEDS = range(100, 300)
FIT_WIDE_SEEDS = range(300, 400)
FIT_EVERYDAY_SEEDS = range(100, 200)
FIT_SCRIPTED_SEEDS = range(100, 160)
CURVE_SEEDS = range(0, 40)
REAL_MIMES = "real mimes"
REAL_EVERYDAY = "real everyday"
FOLDS = 3


def tuning_cases(data: Path) -> Iterator[tuple[str, Case]]:
    """(group, case) for every tuning recording: ``fit mimes``, ``fit everyday``, ``mimes``,
    ``everyday`` (the generator's curve seeds), ``real mimes``, ``real everyday``."""
    from . import people

    def generated(
        seeds: range, group: str, mimes: bool, ranges=strokes.DEFAULT_RANGES
    ) -> Iterator[tuple[str, Case]]:
        for seed in tuning_seeds(seeds):
            if mimes:
                session = people.mime_session(seed, ranges=ranges)
                case = Case(
                    f"people:{seed}",
                    session.track,
                    session.mimes,
                    session.non_mimes,
                    group=session.tracker.joint_set,
                )
            else:
                session = people.everyday_session(seed)
                case = Case(
                    f"everyday:{seed}",
                    session.track,
                    (),
                    session.non_mimes,
                    group=session.tracker.joint_set,
                )
            yield group, case

    yield from generated(FIT_MIME_SEEDS, "fit mimes", True)
    yield from generated(FIT_WIDE_SEEDS, "fit wide mimes", True, strokes.WIDE)
    yield from generated(FIT_EVERYDAY_SEEDS, "fit everyday", False)
    for case in cases.scripted(FIT_SCRIPTED_SEEDS):
        yield "fit scripted", case
    yield from generated(CURVE_SEEDS, "mimes", True)
    yield from generated(CURVE_SEEDS, "everyday", False)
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
    classes: Sequence[str],
    real_weight: float,
    leave_out: int | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Features, leaders, labels and balanced weights of every labelled candidate of the fit
    data (the real parts without fold ``leave_out``)."""
    features, leaders, labels, weights = [], [], [], []
    for group in (
        "fit mimes",
        "fit wide mimes",
        "fit everyday",
        "fit scripted",
        REAL_MIMES,
        REAL_EVERYDAY,
    ):
        for recording in groups.get(group, ()):
            if group in (REAL_MIMES, REAL_EVERYDAY) and fold_of(recording) == leave_out:
                continue
            for hop, hop_labels in zip(recording.hops, recording.labels, strict=True):
                for candidate, label in zip(hop.candidates, hop_labels, strict=True):
                    if label < 0:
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
    classes: Sequence[str],
    real_weight: float,
    n_trees: int,
    leave_out: int | None = None,
) -> MimeRejection:
    X, leaders, labels, weights = training_set(groups, classes, real_weight, leave_out)
    return MimeRejection.fit(X, list(leaders), labels, weights, n_trees=n_trees)


def cross_validated_curve(
    groups: Mapping[str, Sequence[Recording]],
    model: BehaviourModel,
    config: RecogniserConfig,
    real_weight: float,
    n_trees: int,
    thresholds: Sequence[float],
) -> list[operating_curve.Point]:
    """The tuning curve: each real subject scored by the model fitted without its fold; the
    generator's curve seeds (never fitted on) split among the folds' models."""
    per_fold = []
    for fold in range(FOLDS):
        rejection = fit(groups, model.classes, real_weight, n_trees, leave_out=fold)
        held_out = {
            "mimes": groups["mimes"][fold::FOLDS],
            "everyday": groups["everyday"][fold::FOLDS],
            "real mimes": [r for r in groups[REAL_MIMES] if fold_of(r) == fold],
            "real everyday": [r for r in groups[REAL_EVERYDAY] if fold_of(r) == fold],
        }
        per_fold.append(operating_curve.sweep(held_out, model, config, rejection, thresholds))
        print(f"fold {fold} swept", file=sys.stderr)
    return [operating_curve.merge(points) for points in zip(*per_fold, strict=True)]


def write_parameters(rejection: MimeRejection, threshold: float, command: str) -> None:
    text = pprint.pformat(rejection.as_dict(), width=96, compact=True, sort_dicts=False)
    PARAMETERS.write_text(
        '"""Fitted parameters of :mod:`recogniser.rejection` and the threshold chosen for them\n'
        f'(written by ``{command}``; do not edit by hand)."""\n\n'
        "from math import inf  # a leaf's threshold may be infinite\n\n"
        f"THRESHOLD = {threshold!r}\n\n"
        f"PARAMETERS: dict = {text}\n"
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--real-weight", type=float, default=20.0)
    parser.add_argument("--trees", type=int, default=100)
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

    model, config = train()
    groups: dict[str, list[Recording]] = {}
    if args.cache is not None and args.cache.exists():
        groups = pickle.loads(args.cache.read_bytes())
    # Record what the cache lacks (a group added since it was written).
    missing = (item for item in tuning_cases(shared_data()) if item[0] not in groups)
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
        rejection = fit(groups, model.classes, args.real_weight, args.trees)
        flags = [a for a in (argv if argv is not None else sys.argv[1:]) if a != "--write"]
        if args.cache is not None:
            flags = [a for a in flags if a not in ("--cache", str(args.cache))]
        write_parameters(rejection, chosen.threshold, " ".join([COMMAND, *flags]))
        print(f"wrote {PARAMETERS}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
