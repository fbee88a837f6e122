"""The datasets of the reproduced tables: the synthetic quadrotor set, Japanese vowels
(shipped inside aeon), and ``.ts`` archives a user passes (Auslan, character trajectories).

Every dataset becomes one collection ``X (n, d, l)`` of equal length: unequal-length cases
are resampled by linear interpolation (:func:`resample_cases`), since every decomposition
needs one length.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from recogniser.evaluation import EvaluationError, holdout_splits, kfold_splits
from recogniser.pipeline import RecogniserConfig, prepare_flights
from recogniser.synthetic_flights import synthetic_behaviours

from .seed_tables import FOLDS, TITLES


def dataset(name: str, args: argparse.Namespace, path: str | None):
    """``X (n, d, l)``, labels, outer splits and a protocol description for one table."""
    if name == "quadrotor":
        library = synthetic_behaviours(args.flights, random_state=args.seed)
        X = prepare_flights(library, RecogniserConfig())
        y = np.array([t.label for t in library])
        splits = kfold_splits(y, FOLDS[name], args.repeats, args.seed)
        return X, y, splits, f"stratified 5-fold x {args.repeats}, seed {args.seed}"
    if name == "vowels":
        from aeon.datasets import load_japanese_vowels

        train, y_train = load_japanese_vowels(split="train")
        test, y_test = load_japanese_vowels(split="test")
        X = resample_cases([*train, *test], args.vowel_length)
        y = np.concatenate([y_train, y_test]).astype(str)
        splits = holdout_splits(len(train), len(test))
        return X, y, splits, f"hold-out {len(train)}/{len(test)}, resampled to {args.vowel_length}"
    if path is None:
        raise EvaluationError(f"{TITLES[name]} needs --{name} PATH")
    X, y = load_ts(path, args.vowel_length if name == "auslan" else 60)
    splits = kfold_splits(y, FOLDS[name], args.repeats, args.seed)
    return X, y, splits, f"stratified {FOLDS[name]}-fold x {args.repeats}, seed {args.seed}"


def resample_cases(cases, length: int) -> np.ndarray:
    """Unequal-length cases ``(d, l_i)`` linearly interpolated onto ``length`` samples."""
    out = []
    for case in cases:
        case = np.asarray(case, dtype=float)
        source = np.linspace(0.0, 1.0, case.shape[1])
        target = np.linspace(0.0, 1.0, length)
        out.append(np.stack([np.interp(target, source, channel) for channel in case]))
    return np.stack(out)


def load_ts(path: str, length: int) -> tuple[np.ndarray, np.ndarray]:
    """Every case of a ``.ts`` file (or of all ``.ts`` files in a folder), resampled."""
    from aeon.datasets import load_from_ts_file

    source = Path(path)
    files = sorted(source.glob("*.ts")) if source.is_dir() else [source]
    if not files or not all(f.is_file() for f in files):
        raise EvaluationError(f"{path}: no .ts file found")
    cases: list = []
    labels: list[str] = []
    for file in files:
        X, y = load_from_ts_file(str(file))
        cases.extend(list(X))
        labels.extend(np.asarray(y).astype(str))
    cases = [np.asarray(c, dtype=float) for c in cases]
    cases = [c[:, np.isfinite(c).all(axis=0)] for c in cases]  # unequal length padded by NaN
    return resample_cases(cases, length), np.asarray(labels)
