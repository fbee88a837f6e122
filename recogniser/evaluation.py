"""Evaluation protocols, metrics and the false-command counter, as plain functions.

Everything here works on a collection ``X (n, d, l)`` with labels ``y (n,)`` (and, for
leave-one-subject-out, ``subjects (n,)``) and on any scikit-learn estimator built by a
factory (a zero-argument callable returning an unfitted estimator, so every fold starts
from scratch). Results are plain dicts of numbers and lists, ready for JSON; printing,
plots, files and progress bars live at the edge (:mod:`evaluation.reports`).

Protocols
    * :func:`holdout_splits` -- a given train/test split (one split).
    * :func:`kfold_splits` -- stratified k-fold repeated r times, seeded
      (``sklearn.model_selection.RepeatedStratifiedKFold``).
    * :func:`loso_splits` -- leave one subject out: every subject is the test set once and
      never appears on both sides.
    * Robot-to-human (train on the behaviour library, test on human recordings) is one
      hold-out split whose two sides come from different sources; the service builds it.

Metrics (:func:`classification_metrics`)
    accuracy, balanced accuracy (mean per-class recall), per-class precision and recall,
    confusion matrix (rows = true class, columns = predicted), all over a fixed label order.
    :func:`evaluate` reports accuracy and balanced accuracy as mean and standard deviation
    over splits (population std, ``ddof=0``, over all r x k folds) and the confusion matrix
    summed over splits.

Geometric separability (seed 2.5, Thornton 1997)
    The fraction of samples whose nearest neighbour (Euclidean, in feature space, the
    sample itself excluded) shares their class: a leave-one-out 1-NN accuracy.

Hyper-parameter selection (:func:`select_parameters`)
    The seed chose ``k`` and ``d`` per dataset, "best on the data", without saying how. We
    choose them by an inner stratified k-fold on the *training* data only, over a small grid,
    keeping the best mean accuracy (ties go to the first grid entry, so list simpler models
    first).

False command rate (:func:`count_false_commands`)
    On recordings of people who are not miming quadrotor behaviours, every decision that
    changes the current behaviour to something other than ``no_gesture`` is a command the
    drone would wrongly obey. The rate is commands per minute of recording.
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np
from sklearn.base import BaseEstimator
from sklearn.decomposition import NMF
from sklearn.metrics import confusion_matrix
from sklearn.model_selection import RepeatedStratifiedKFold, StratifiedKFold

from .features import CanonicalVariates, StackedPCA, VectorisedPCA, as_collection
from .types import NO_GESTURE

Split = tuple[np.ndarray, np.ndarray]
EstimatorFactory = Callable[[], BaseEstimator]


class EvaluationError(ValueError):
    """An evaluation that cannot be run as asked; the message says what to change."""


def check_labels(y: np.ndarray, what: str = "the data") -> np.ndarray:
    """Raise unless ``y`` holds at least two classes; return the sorted classes."""
    classes = np.unique(np.asarray(y))
    if classes.size < 2:
        only = f" (only {str(classes[0])!r})" if classes.size else ""
        raise EvaluationError(f"{what} has {classes.size} class{only}; need at least two")
    return classes


def holdout_splits(n_train: int, n_test: int) -> list[Split]:
    """The one split of a given hold-out: the first ``n_train`` cases train, the rest test."""
    if n_train < 1 or n_test < 1:
        raise EvaluationError(f"hold-out needs training and test cases, got {n_train} and {n_test}")
    return [(np.arange(n_train), np.arange(n_train, n_train + n_test))]


def kfold_splits(
    y: np.ndarray, n_folds: int = 5, n_repeats: int = 10, random_state: int = 0
) -> list[Split]:
    """Stratified ``n_folds``-fold cross-validation repeated ``n_repeats`` times.

    Raises :class:`EvaluationError` when a class has fewer than ``n_folds`` samples (a fold
    would miss it) or there are fewer than two classes.
    """
    y = np.asarray(y)
    check_labels(y)
    if n_folds < 2:
        raise EvaluationError(f"k-fold needs at least 2 folds, got {n_folds}")
    if n_repeats < 1:
        raise EvaluationError(f"k-fold needs at least 1 repeat, got {n_repeats}")
    classes, counts = np.unique(y, return_counts=True)
    short = [f"{str(c)!r} ({n})" for c, n in zip(classes, counts, strict=True) if n < n_folds]
    if short:
        raise EvaluationError(
            f"too few samples for {n_folds} folds: every class needs at least {n_folds}, "
            f"but {', '.join(short)} {'has' if len(short) == 1 else 'have'} fewer; "
            "use fewer folds or record more"
        )
    splitter = RepeatedStratifiedKFold(
        n_splits=n_folds, n_repeats=n_repeats, random_state=random_state
    )
    return [(train, test) for train, test in splitter.split(np.zeros(len(y)), y)]


def loso_splits(subjects: Sequence[Any]) -> list[Split]:
    """Leave one subject out: one split per subject, that subject's cases as the test set."""
    names_of = np.asarray([None if s is None else str(s) for s in subjects], dtype=object)
    missing = int(sum(s is None for s in names_of))
    if missing:
        raise EvaluationError(
            f"leave-one-subject-out needs a subject for every recording; {missing} have none"
        )
    names = sorted(set(names_of))
    if len(names) < 2:
        raise EvaluationError(f"leave-one-subject-out needs at least two subjects, got {names}")
    index = np.arange(len(names_of))
    return [(index[names_of != name], index[names_of == name]) for name in names]


def classification_metrics(
    y_true: Sequence[Any], y_pred: Sequence[Any], labels: Sequence[Any] | None = None
) -> dict[str, Any]:
    """Accuracy, balanced accuracy, per-class precision/recall and the confusion matrix.

    ``labels`` fixes the class order (default: the sorted union of both). A class that is
    never predicted has precision 0; one absent from ``y_true`` has recall 0 and is left out
    of the balanced accuracy (as in scikit-learn).
    """
    true = np.asarray(y_true)
    pred = np.asarray(y_pred)
    order = list(np.unique(np.concatenate([true, pred])) if labels is None else labels)
    matrix = confusion_matrix(true, pred, labels=order)
    return _metrics_from_confusion(matrix, order)


def _metrics_from_confusion(matrix: np.ndarray, labels: Sequence[Any]) -> dict[str, Any]:
    matrix = np.asarray(matrix)
    true_counts = matrix.sum(axis=1)
    predicted_counts = matrix.sum(axis=0)
    hits = np.diag(matrix)
    recall = np.divide(hits, true_counts, out=np.zeros(len(hits)), where=true_counts > 0)
    precision = np.divide(
        hits, predicted_counts, out=np.zeros(len(hits)), where=predicted_counts > 0
    )
    total = matrix.sum()
    return {
        "labels": [str(label) for label in labels],
        "accuracy": float(hits.sum() / total) if total else 0.0,
        "balanced_accuracy": float(recall[true_counts > 0].mean()) if total else 0.0,
        "precision": {str(c): float(p) for c, p in zip(labels, precision, strict=True)},
        "recall": {str(c): float(r) for c, r in zip(labels, recall, strict=True)},
        "support": {str(c): int(n) for c, n in zip(labels, true_counts, strict=True)},
        "confusion": matrix.astype(int).tolist(),
    }


def evaluate(
    factory: EstimatorFactory,
    X: np.ndarray,
    y: np.ndarray,
    splits: Iterable[Split],
    labels: Sequence[Any] | None = None,
    progress: Callable[[Iterable[Split]], Iterable[Split]] | None = None,
) -> dict[str, Any]:
    """Fit a fresh estimator on each split's training cases and score its test cases.

    Parameters
    ----------
    factory : callable
        Returns an unfitted estimator (called once per split).
    X : array (n, d, l) or (n, features)
    y : array (n,)
    splits : iterable of (train indices, test indices)
    labels : sequence, optional
        Class order of the confusion matrix (default: sorted classes of ``y``).
    progress : callable, optional
        Wraps the splits (e.g. a progress bar); must yield them unchanged.

    Returns
    -------
    dict
        ``accuracy_mean``/``accuracy_std``, ``balanced_accuracy_mean``/``_std``, ``folds``
        (per-split accuracy, balanced accuracy, fit and predict seconds), the summed
        confusion matrix with per-class precision/recall (:func:`classification_metrics`),
        and ``fit_seconds``/``predict_seconds`` totals.
    """
    y = np.asarray(y)
    labels = list(np.unique(y) if labels is None else labels)
    splits = list(splits)
    wrapped = progress(splits) if progress is not None else splits
    total = np.zeros((len(labels), len(labels)), dtype=int)
    folds = []
    for train, test in wrapped:
        estimator = factory()
        start = time.perf_counter()
        estimator.fit(X[train], y[train])
        fitted = time.perf_counter()
        predicted = estimator.predict(X[test])
        done = time.perf_counter()
        matrix = confusion_matrix(y[test], predicted, labels=labels)
        total += matrix
        fold = _metrics_from_confusion(matrix, labels)
        folds.append(
            {
                "accuracy": fold["accuracy"],
                "balanced_accuracy": fold["balanced_accuracy"],
                "n_train": len(train),
                "n_test": len(test),
                "fit_seconds": fitted - start,
                "predict_seconds": done - fitted,
            }
        )
    if not folds:
        raise EvaluationError("no splits to evaluate")
    accuracy = np.array([f["accuracy"] for f in folds])
    balanced = np.array([f["balanced_accuracy"] for f in folds])
    result = _metrics_from_confusion(total, labels)
    result.pop("accuracy")
    result.pop("balanced_accuracy")
    return {
        "accuracy_mean": float(accuracy.mean()),
        "accuracy_std": float(accuracy.std()),
        "balanced_accuracy_mean": float(balanced.mean()),
        "balanced_accuracy_std": float(balanced.std()),
        "n_splits": len(folds),
        "fit_seconds": float(sum(f["fit_seconds"] for f in folds)),
        "predict_seconds": float(sum(f["predict_seconds"] for f in folds)),
        **result,
        "folds": folds,
    }


def geometric_separability(features: np.ndarray, y: np.ndarray) -> float:
    """Fraction of samples whose nearest other sample (Euclidean) shares their class.

    Examples
    --------
    >>> F = np.array([[0.0], [0.1], [5.0], [5.1]])
    >>> geometric_separability(F, np.array(["a", "a", "b", "b"]))
    1.0
    """
    features = np.asarray(features, dtype=float).reshape(len(features), -1)
    y = np.asarray(y)
    if len(y) < 2:
        raise EvaluationError("separability needs at least two samples")
    squared = (features**2).sum(axis=1)
    distance = squared[:, None] - 2.0 * features @ features.T + squared[None, :]
    np.fill_diagonal(distance, np.inf)
    nearest = np.argmin(distance, axis=1)
    return float(np.mean(y[nearest] == y))


def select_parameters(
    make: Callable[..., BaseEstimator],
    grid: Sequence[dict[str, Any]],
    X: np.ndarray,
    y: np.ndarray,
    n_folds: int = 3,
    random_state: int = 0,
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """Choose keyword arguments for ``make`` by inner stratified CV on training data.

    Returns the best entry of ``grid`` (highest mean accuracy; the first on ties) and the
    score of every entry. Folds shrink to the smallest class size when needed.
    """
    y = np.asarray(y)
    if not grid:
        raise EvaluationError("empty parameter grid")
    smallest = int(np.unique(y, return_counts=True)[1].min())
    folds = max(2, min(n_folds, smallest))
    if smallest < 2:
        return dict(grid[0]), [{"params": dict(grid[0]), "accuracy": float("nan")}]
    splitter = StratifiedKFold(n_splits=folds, shuffle=True, random_state=random_state)
    splits = list(splitter.split(np.zeros(len(y)), y))
    scores = []
    for params in grid:
        accuracy = [
            float(np.mean(make(**params).fit(X[tr], y[tr]).predict(X[te]) == y[te]))
            for tr, te in splits
        ]
        scores.append({"params": dict(params), "accuracy": float(np.mean(accuracy))})
    best = max(range(len(grid)), key=lambda i: (scores[i]["accuracy"], -i))
    return dict(grid[best]), scores


def count_false_commands(decisions: Iterable[Any], minutes: float) -> dict[str, Any]:
    """Count the commands a stream emitted over ``minutes`` of non-mime motion.

    A command is a decision with ``changed`` set whose ``behaviour`` is not ``no_gesture``
    (returning to ``no_gesture`` never moves the drone). Decisions need only the attributes
    ``changed``, ``behaviour`` and ``time``.

    Returns
    -------
    dict
        ``minutes``, ``commands``, ``commands_per_minute``, ``behaviours`` (count per
        behaviour) and ``times`` (seconds of each command, on the decisions' clock).
    """
    if minutes < 0:
        raise EvaluationError(f"minutes must be non-negative, got {minutes}")
    commands = [d for d in decisions if d.changed and d.behaviour != NO_GESTURE]
    behaviours = Counter(d.behaviour for d in commands)
    return {
        "minutes": float(minutes),
        "commands": len(commands),
        "commands_per_minute": len(commands) / minutes if minutes > 0 else 0.0,
        "behaviours": dict(sorted(behaviours.items())),
        "times": [float(d.time) for d in commands],
    }


def merge_false_commands(counts: Iterable[dict[str, Any]]) -> dict[str, Any]:
    """Add up :func:`count_false_commands` results of several recordings (times dropped)."""
    minutes, commands = 0.0, 0
    behaviours: Counter[str] = Counter()
    recordings = 0
    for count in counts:
        minutes += count["minutes"]
        commands += count["commands"]
        behaviours.update(count["behaviours"])
        recordings += 1
    return {
        "recordings": recordings,
        "minutes": minutes,
        "commands": commands,
        "commands_per_minute": commands / minutes if minutes > 0 else 0.0,
        "behaviours": dict(sorted(behaviours.items())),
    }


DECOMPOSITIONS = ("pca", "svd", "nmf", "cv")
STACKINGS = ("proposed", "traditional")


def decomposition_features(
    X: np.ndarray,
    y: np.ndarray,
    method: str,
    stacking: str,
    n_modes: int,
    random_state: int = 0,
) -> np.ndarray:
    """Features of a whole collection for the separability curves of seed figure 2.3.

    ``method`` is ``pca`` (centred SVD), ``svd`` (uncentred), ``nmf`` or ``cv`` (canonical
    variates, traditional stacking only: it is defined on vectorised trajectories).
    ``stacking`` ``proposed`` keeps ``n_modes`` temporal modes shared by all d dimensions
    (effective dimensionality ``n_modes * d``); ``traditional`` keeps ``n_modes`` modes of
    the vectorised trajectories (effective dimensionality ``n_modes``).

    NMF needs non-negative data: the collection is shifted by its global minimum first
    (the seed does not say how it made its data non-negative).
    """
    X = as_collection(X)
    n, d, length = X.shape
    if method not in DECOMPOSITIONS or stacking not in STACKINGS:
        raise EvaluationError(f"unknown decomposition {method!r}/{stacking!r}")
    if method == "cv":
        if stacking != "traditional":
            raise EvaluationError("canonical variates are defined on the traditional stacking")
        return CanonicalVariates(n_components=n_modes).fit(X, y).transform(X)
    if method in ("pca", "svd"):
        centre = method == "pca"
        if stacking == "proposed":
            return StackedPCA(n_modes=n_modes, centre=centre).fit_transform(X)
        return VectorisedPCA(n_components=n_modes, centre=centre).fit_transform(X)
    shifted = X - X.min()
    rows = shifted.reshape(n * d, length) if stacking == "proposed" else shifted.reshape(n, -1)
    nmf = NMF(n_components=n_modes, init="nndsvda", max_iter=400, random_state=random_state)
    coefficients = nmf.fit_transform(rows)
    return coefficients.reshape(n, -1)


def separability_curves(
    X: np.ndarray,
    y: np.ndarray,
    modes: Sequence[int],
    random_state: int = 0,
) -> list[dict[str, Any]]:
    """Separability against effective dimensionality for every decomposition and stacking.

    Returns one dict per curve: ``method``, ``stacking``, ``dimensions`` and
    ``separability`` (lists of equal length, one entry per usable mode count).
    """
    X = as_collection(X)
    n, d, length = X.shape
    curves = []
    for method in DECOMPOSITIONS:
        for stacking in STACKINGS:
            if method == "cv" and stacking == "proposed":
                continue
            limit = length if stacking == "proposed" else min(n, d * length)
            dims, values = [], []
            for m in modes:
                if m > limit:
                    continue
                features = decomposition_features(X, y, method, stacking, m, random_state)
                dims.append(int(features.shape[1]))
                values.append(geometric_separability(features, y))
            curves.append(
                {"method": method, "stacking": stacking, "dimensions": dims, "separability": values}
            )
    return curves
