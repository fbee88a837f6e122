"""Protocols, metrics, separability and the false-command counter of recogniser.evaluation."""

from __future__ import annotations

import ast
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from sklearn.metrics import balanced_accuracy_score, precision_score, recall_score
from sklearn.neighbors import KNeighborsClassifier
from sklearn.pipeline import Pipeline

from recogniser import evaluation
from recogniser.evaluation import (
    EvaluationError,
    classification_metrics,
    count_false_commands,
    evaluate,
    geometric_separability,
    holdout_splits,
    kfold_splits,
    loso_splits,
    merge_false_commands,
    select_parameters,
    separability_curves,
)
from recogniser.features import StackedPCA


def toy_collection(n_per_class: int = 12, random_state: int = 0):
    """Three classes of 2D trajectories: rising, falling, flat, plus noise."""
    rng = np.random.default_rng(random_state)
    t = np.linspace(0, 1, 16)
    shapes = {"up": t, "down": 1 - t, "flat": np.full_like(t, 0.5)}
    X, y = [], []
    for label, shape in shapes.items():
        for _ in range(n_per_class):
            X.append(np.stack([shape, rng.normal(0, 0.05, t.size)]) + rng.normal(0, 0.05, (2, 16)))
            y.append(label)
    return np.array(X), np.array(y)


def factory():
    return Pipeline([("features", StackedPCA(n_modes=2)), ("knn", KNeighborsClassifier(3))])


def test_kfold_counts_and_stratification():
    y = np.repeat(["a", "b", "c"], [10, 15, 20])
    splits = kfold_splits(y, n_folds=5, n_repeats=3, random_state=0)
    assert len(splits) == 15
    for repeat in range(3):
        tests = np.concatenate([test for _, test in splits[5 * repeat : 5 * repeat + 5]])
        assert sorted(tests.tolist()) == list(range(len(y)))  # each case tested once per repeat
    for train, test in splits:
        assert not set(train) & set(test)
        assert dict(zip(*np.unique(y[test], return_counts=True), strict=False)) == {
            "a": 2,
            "b": 3,
            "c": 4,
        }


def test_kfold_same_seed_same_splits_other_seed_differs():
    y = np.repeat(["a", "b"], 10)
    first, again = kfold_splits(y, 5, 2, random_state=3), kfold_splits(y, 5, 2, random_state=3)
    other = kfold_splits(y, 5, 2, random_state=4)
    assert all(np.array_equal(a[1], b[1]) for a, b in zip(first, again, strict=True))
    assert not all(np.array_equal(a[1], b[1]) for a, b in zip(first, other, strict=True))


def test_kfold_refuses_too_few_samples_and_one_class():
    with pytest.raises(EvaluationError, match=r"too few samples for 5 folds.*'b' \(3\)"):
        kfold_splits(np.array(["a"] * 10 + ["b"] * 3), 5, 1)
    with pytest.raises(EvaluationError, match="1 class"):
        kfold_splits(np.array(["a"] * 10), 5, 1)


def test_loso_never_puts_a_subject_on_both_sides():
    subjects = ["p1", "p1", "p2", "p3", "p3", "p3", "p2"]
    splits = loso_splits(subjects)
    assert len(splits) == 3
    names = np.array(subjects)
    for train, test in splits:
        assert len(set(names[test])) == 1
        assert not set(names[train]) & set(names[test])
        assert len(train) + len(test) == len(subjects)
    with pytest.raises(EvaluationError, match="subject for every recording"):
        loso_splits(["p1", None])
    with pytest.raises(EvaluationError, match="two subjects"):
        loso_splits(["p1", "p1"])


def test_holdout_split():
    [(train, test)] = holdout_splits(3, 2)
    assert train.tolist() == [0, 1, 2] and test.tolist() == [3, 4]


def test_metrics_match_sklearn():
    rng = np.random.default_rng(1)
    labels = ["a", "b", "c", "d"]
    y_true = rng.choice(labels[:3], 60)
    y_pred = rng.choice(labels, 60)
    metrics = classification_metrics(y_true, y_pred, labels)
    assert metrics["accuracy"] == pytest.approx(np.mean(y_true == y_pred))
    assert metrics["balanced_accuracy"] == pytest.approx(balanced_accuracy_score(y_true, y_pred))
    precision = precision_score(y_true, y_pred, labels=labels, average=None, zero_division=0)
    recall = recall_score(y_true, y_pred, labels=labels, average=None, zero_division=0)
    assert [metrics["precision"][c] for c in labels] == pytest.approx(precision)
    assert [metrics["recall"][c] for c in labels] == pytest.approx(recall)
    assert np.sum(metrics["confusion"]) == 60


def test_evaluate_same_seed_same_numbers_and_shape_of_result():
    X, y = toy_collection()
    first = evaluate(factory, X, y, kfold_splits(y, 3, 2, random_state=0))
    again = evaluate(factory, X, y, kfold_splits(y, 3, 2, random_state=0))
    assert first["n_splits"] == 6 and len(first["folds"]) == 6
    assert first["accuracy_mean"] == again["accuracy_mean"]
    assert first["accuracy_std"] == again["accuracy_std"]
    assert first["confusion"] == again["confusion"]
    assert np.sum(first["confusion"]) == 2 * len(y)  # every case tested once per repeat
    assert first["accuracy_mean"] > 0.9
    assert first["labels"] == ["down", "flat", "up"]


def test_geometric_separability_known_answers():
    F = np.array([[0.0], [0.1], [10.0], [10.1]])
    assert geometric_separability(F, np.array(["a", "a", "b", "b"])) == 1.0
    # Interleaved classes: every nearest neighbour is of the other class.
    F = np.array([[0.0], [1.0], [2.0], [3.0]]) ** 2  # 0, 1, 4, 9
    assert geometric_separability(F, np.array(["a", "b", "a", "b"])) == 0.0
    # The b at 1.0 is nearest the a at 0.2; the other three have a same-class neighbour.
    F = np.array([[0.0], [0.2], [1.0], [5.0]])
    assert geometric_separability(F, np.array(["a", "a", "b", "b"])) == 0.75


def test_separability_curves_cover_every_method():
    X, y = toy_collection(8)
    curves = separability_curves(X, y, modes=[1, 2])
    kinds = {(c["method"], c["stacking"]) for c in curves}
    assert ("cv", "traditional") in kinds and ("nmf", "proposed") in kinds and len(kinds) == 7
    proposed = next(c for c in curves if c["method"] == "pca" and c["stacking"] == "proposed")
    assert proposed["dimensions"] == [2, 4]  # modes x 2 channels
    assert all(0.0 <= s <= 1.0 for c in curves for s in c["separability"])


def test_select_parameters_uses_training_data_and_reports_all():
    X, y = toy_collection()

    def make(k):
        return Pipeline([("f", StackedPCA(n_modes=1)), ("knn", KNeighborsClassifier(k))])

    # k = 23 of 24 training windows is nearly a vote of everything; k = 1
    # separates the three shapes. The worse entry is listed first: order must not decide.
    best, scores = select_parameters(make, [{"k": 23}, {"k": 1}], X, y, 3, 0)
    assert best == {"k": 1}
    assert [s["params"] for s in scores] == [{"k": 23}, {"k": 1}]
    assert scores[1]["accuracy"] > 0.9 and scores[0]["accuracy"] < scores[1]["accuracy"] - 0.2
    # On a tie the first entry wins (list simpler models first).
    tied, _ = select_parameters(make, [{"k": 1}, {"k": 1}], X, y, 3, 0)
    assert tied == {"k": 1}


@dataclass
class FakeDecision:
    time: float
    behaviour: str
    changed: bool


def test_false_command_counter_on_hand_made_decisions():
    decisions = [
        FakeDecision(0.1, "no_gesture", False),
        FakeDecision(0.2, "hover", True),  # command
        FakeDecision(0.3, "hover", False),
        FakeDecision(0.4, "no_gesture", True),  # back to rest: not a command
        FakeDecision(0.5, "land", True),  # command
        FakeDecision(0.6, "hover", True),  # command (switch)
    ]
    count = count_false_commands(decisions, minutes=2.0)
    assert count["commands"] == 3
    assert count["commands_per_minute"] == 1.5
    assert count["behaviours"] == {"hover": 2, "land": 1}
    assert count["times"] == [0.2, 0.5, 0.6]
    total = merge_false_commands([count, count_false_commands([], minutes=1.0)])
    assert total["commands"] == 3 and total["minutes"] == 3.0 and total["recordings"] == 2
    assert total["commands_per_minute"] == 1.0


def test_evaluation_imports_only_the_numeric_stack():
    tree = ast.parse(Path(evaluation.__file__).read_text())
    roots = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            roots |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            roots.add(node.module.split(".")[0])
    assert roots <= {"__future__", "time", "collections", "typing", "numpy", "scipy", "sklearn"}
