"""How well does the recogniser label recorded gestures (``pantomime eval``)?

Input is anything :func:`tracker.load.load_any` reads (a recording folder, a CSV, a
NATOPS ``.ts``); MSRC-12 sequences and UTKinect takes are cut into their labelled
gestures first (:func:`tracker.importers.msrc12_instances`,
:func:`tracker.importers.utkinect_segments`). Each recording becomes the normalised path
of its most informative hand (:func:`recogniser.pipeline.prepare_gesture`), so every
protocol classifies exactly what the stream would see.

Protocols (``--protocol``)
    ``holdout``  train on PATH, test on ``--test PATH`` (the given split); without
                 ``--test``, a stratified seeded ``--test-fraction`` of PATH.
    ``kfold``    stratified ``--folds`` x ``--repeats``, seeded by ``--seed``.
    ``loso``     leave one subject out (recordings must name their subject).
    ``robot-to-human``  fit on the behaviour library (``--library synthetic`` or a
                 recording folder of flights) and classify every human recording: the
                 pantomime setting. Labels must be behaviours of the library.

Output: the table on stdout; ``report.json`` (every number and the exact configuration)
and ``confusion.png`` in ``--out`` (default ``./out/eval-<name>/``). Errors a user can fix
are one line on stderr, ``pantomime eval: <message>``, exit code 2.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from recogniser.evaluation import (
    EvaluationError,
    check_labels,
    evaluate,
    holdout_splits,
    kfold_splits,
    loso_splits,
)
from recogniser.pipeline import RecogniserConfig, make_classifier, prepare_flights, prepare_gesture
from recogniser.track import JointTrack
from service import library

from . import reports

PROTOCOLS = ("holdout", "kfold", "loso", "robot-to-human")


def evaluate_command(args: argparse.Namespace) -> tuple[dict[str, Any], str]:
    """Run the evaluation that ``args`` describe; return the report and its text."""
    if args.quick:
        args.repeats = min(args.repeats, 2)
        args.library_size = min(args.library_size, 30)
    config = replace(
        RecogniserConfig(),
        length=args.length,
        n_modes=args.modes,
        n_neighbors=args.neighbors,
        compensate=not args.no_compensate,
    )
    min_duration = (
        config.min_coverage * config.window if args.min_duration is None else args.min_duration
    )
    started = time.perf_counter()
    tracks = usable(load_gestures(args.path), min_duration, args.skip_short)
    X, y, subjects = collection(tracks, config)
    show = reports.progress if not args.no_progress else None

    def bar(splits):
        return show(splits, f"eval {args.protocol}") if show else splits

    library_info: dict[str, Any] | None = None
    if args.protocol == "robot-to-human":
        library = load_library(args.library, args.library_size, args.seed)
        X_lib = prepare_flights(library, config)
        y_lib = np.array([t.label for t in library])
        behaviours = check_labels(y_lib, "the behaviour library")
        unknown = sorted(set(y) - set(behaviours))
        if unknown:
            raise EvaluationError(
                f"labels not among the library's behaviours: {', '.join(map(str, unknown))} "
                f"(library: {', '.join(map(str, behaviours))}); relabel the recordings "
                "as behaviours or use --protocol kfold"
            )
        labels = list(behaviours)
        X_all = np.concatenate([X_lib, X])
        y_all = np.concatenate([y_lib, y])
        splits = holdout_splits(len(y_lib), len(y))
        result = evaluate(lambda: make_classifier(config), X_all, y_all, splits, labels, bar)
        library_info = {"source": args.library, "flights": len(y_lib), "behaviours": labels}
    elif args.protocol == "holdout":
        check_labels(y, "the training set")
        if args.test:
            test_tracks = usable(load_gestures(args.test), min_duration, args.skip_short)
            X_test, y_test, _ = collection(test_tracks, config)
            unknown = sorted(set(y_test) - set(y))
            if unknown:
                raise EvaluationError(
                    f"unknown labels in the test set (not in training): "
                    f"{', '.join(map(str, unknown))}"
                )
            X_all, y_all = np.concatenate([X, X_test]), np.concatenate([y, y_test])
            splits = holdout_splits(len(y), len(y_test))
        else:
            X_all, y_all = X, y
            splits = stratified_holdout(y, args.test_fraction, args.seed)
        result = evaluate(lambda: make_classifier(config), X_all, y_all, splits, None, bar)
    elif args.protocol == "kfold":
        splits = kfold_splits(y, args.folds, args.repeats, args.seed)
        result = evaluate(lambda: make_classifier(config), X, y, splits, None, bar)
    else:
        check_labels(y)
        splits = loso_splits(subjects)
        result = evaluate(lambda: make_classifier(config), X, y, splits, None, bar)

    title = f"{output_name(args.path)}: {args.protocol}"
    report = {
        "title": title,
        "command": command_line(args),
        "arguments": {k: v for k, v in vars(args).items() if k != "func"},
        "recogniser": config.as_dict(),
        "classifier": "StackedPCA + BiasCompensatedKNN (recogniser.pipeline.make_classifier)",
        "data": {
            "path": str(args.path),
            "recordings": len(y),
            "classes": {
                str(c): int(n) for c, n in zip(*np.unique(y, return_counts=True), strict=False)
            },
            "subjects": sorted({str(s) for s in subjects if s is not None}),
            "min_duration": min_duration,
        },
        "library": library_info,
        "protocol": args.protocol,
        "seconds": time.perf_counter() - started,
        "environment": reports.environment(),
        "result": result,
    }
    return report, reports.summary_text(title, result)


def load_gestures(path: str | Path) -> list[JointTrack]:
    """Labelled gestures from a path: MSRC-12 and UTKinect cut into their instances."""
    from tracker import importers
    from tracker.load import load_any

    path = Path(path)
    files = sorted(path.iterdir()) if path.is_dir() else [path]
    msrc = [f for f in files if f.name.endswith(".csv.xz") or f.name.endswith(".tagstream")]
    takes = [f for f in files if f.name.startswith("joints_") and f.suffix == ".txt"]
    if msrc and not (path / "manifest.json").exists():
        tracks = []
        for file in files:
            if file.name.endswith(".csv.xz"):
                tracks.extend(importers.msrc12_instances(file))
        return tracks
    if takes and not (path / "manifest.json").exists():
        return [segment for take in takes for segment in importers.utkinect_segments(take)]
    return load_any(path)


def usable(tracks: list[JointTrack], min_duration: float, skip_short: bool) -> list[JointTrack]:
    """Check labels and length; too-short recordings are an error unless skipped."""
    if not tracks:
        raise EvaluationError("no recordings found")
    unlabelled = [t.source or str(i) for i, t in enumerate(tracks) if t.label is None]
    if unlabelled:
        raise EvaluationError(
            f"{len(unlabelled)} recording(s) have no label, e.g. {unlabelled[0]}; "
            "eval needs labelled gestures"
        )
    is_short = [t.duration < min_duration or t.n_frames < 2 for t in tracks]
    short = [t for t, s in zip(tracks, is_short, strict=True) if s]
    if short and not skip_short:
        example = short[0]
        raise EvaluationError(
            f"{len(short)} recording(s) too short for the window: need at least "
            f"{min_duration:.2f} s, e.g. {example.source or example.label} lasts "
            f"{example.duration:.2f} s ({example.n_frames} frames); "
            "pass --skip-short to drop them or --min-duration to lower the limit"
        )
    keep = [t for t, s in zip(tracks, is_short, strict=True) if not s]
    if short:
        print(f"pantomime eval: skipped {len(short)} too-short recording(s)", file=sys.stderr)
    return keep


def collection(
    tracks: list[JointTrack], config: RecogniserConfig
) -> tuple[np.ndarray, np.ndarray, list[str | None]]:
    """Gesture paths ``(n, 3, l)``, labels and subjects."""
    paths = []
    for track in tracks:
        try:
            paths.append(prepare_gesture(track, config).T)
        except ValueError as error:  # GapError: too few tracked frames of the hand
            raise EvaluationError(
                f"{track.source or track.label}: cannot use the recording ({error})"
            ) from error
    y = np.array([str(t.label) for t in tracks])
    return np.stack(paths), y, [t.subject for t in tracks]


def load_library(source: str, n_per_behaviour: int, seed: int) -> list[JointTrack]:
    try:
        return library.load_library(source, n_per_behaviour, seed)
    except (FileNotFoundError, ValueError) as error:
        raise EvaluationError(str(error)) from error


def stratified_holdout(y: np.ndarray, fraction: float, seed: int):
    from sklearn.model_selection import StratifiedShuffleSplit

    if not 0 < fraction < 1:
        raise EvaluationError(f"--test-fraction must be between 0 and 1, got {fraction}")
    counts = np.unique(y, return_counts=True)[1]
    if counts.min() < 2:
        raise EvaluationError("hold-out needs at least two recordings of every class")
    splitter = StratifiedShuffleSplit(n_splits=1, test_size=fraction, random_state=seed)
    try:
        return list(splitter.split(np.zeros(len(y)), y))
    except ValueError as error:
        raise EvaluationError(f"cannot split {len(y)} recordings: {error}") from error


def output_name(path: str | Path) -> str:
    name = Path(path).name
    for suffix in (".csv.xz", ".csv", ".ts", ".txt"):
        name = name.removesuffix(suffix)
    return name or "recordings"


def command_line(args: argparse.Namespace) -> str:
    """The ``pantomime eval`` call that reproduces this report."""
    words = ["pantomime", "eval", str(args.path), "--protocol", args.protocol]
    if args.test:
        words += ["--test", str(args.test)]
    words += ["--folds", str(args.folds), "--repeats", str(args.repeats), "--seed", str(args.seed)]
    if args.protocol == "robot-to-human":
        words += ["--library", str(args.library), "--library-size", str(args.library_size)]
    words += ["--length", str(args.length), "--modes", str(args.modes)]
    words += ["--neighbors", str(args.neighbors)]
    if args.no_compensate:
        words.append("--no-compensate")
    return " ".join(words)
