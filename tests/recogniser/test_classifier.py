"""KNN with Bayesian bias compensation, and the lean numpy route that must agree with it."""

import numpy as np
import pytest
from sklearn.metrics import balanced_accuracy_score, recall_score

from recogniser.classifier import BiasCompensatedKNN
from recogniser.lean import LeanModel
from recogniser.pipeline import prepare_flights


def _wide_class_data(rng, n):
    """Class 0 spread wide at the origin; four tight classes around it."""
    centres = [(5.0, 0.0), (-5.0, 0.0), (0.0, 5.0), (0.0, -5.0)]
    X = np.vstack(
        [rng.normal((0.0, 0.0), 3.0, (n, 2))] + [rng.normal(c, 0.3, (n, 2)) for c in centres]
    )
    return X, np.repeat(np.arange(5), n)


def test_compensation_raises_balanced_accuracy_when_one_class_is_spread_wider():
    plain, compensated, wide_plain, wide_compensated = [], [], [], []
    for seed in range(10):
        rng = np.random.default_rng(seed)
        X, y = _wide_class_data(rng, 30)
        X_test, y_test = _wide_class_data(rng, 1000)
        for compensate, scores, wide in (
            (False, plain, wide_plain),
            (True, compensated, wide_compensated),
        ):
            predicted = BiasCompensatedKNN(9, compensate=compensate).fit(X, y).predict(X_test)
            scores.append(balanced_accuracy_score(y_test, predicted))
            wide.append(recall_score(y_test, predicted, average=None)[0])
    # Measured: 0.895 -> 0.914 balanced accuracy, wide-class recall 0.47 -> 0.57.
    assert np.mean(compensated) > np.mean(plain) + 0.01
    assert np.mean(wide_compensated) > np.mean(wide_plain) + 0.05
    assert sum(c > p for c, p in zip(compensated, plain, strict=True)) >= 8


def test_vote_likelihood_rows_are_distributions_and_show_the_bias():
    X, y = _wide_class_data(np.random.default_rng(0), 30)
    model = BiasCompensatedKNN(9).fit(X, y)
    np.testing.assert_allclose(model.vote_likelihood_.sum(axis=1), 1.0)
    # The wide class gets fewer of its own neighbours' votes than the tight classes do.
    diagonal = np.diag(model.vote_likelihood_)
    assert diagonal[0] < diagonal[1:].min()


def test_plain_knn_probabilities_are_vote_fractions():
    X = np.array([[0.0], [0.1], [0.2], [1.0]])
    model = BiasCompensatedKNN(n_neighbors=3, compensate=False).fit(X, ["a", "a", "b", "b"])
    np.testing.assert_allclose(model.predict_proba([[0.05]]), [[2 / 3, 1 / 3]])


def test_priors_are_validated():
    X = np.array([[0.0], [1.0]])
    with pytest.raises(ValueError, match="positive"):
        BiasCompensatedKNN(1, priors=[1.0, -1.0]).fit(X, ["a", "b"])


def test_lean_model_agrees_with_the_estimator(fitted, library):
    pipeline, config = fitted
    lean = LeanModel.from_pipeline(pipeline)
    rng = np.random.default_rng(7)
    X = prepare_flights(library[::7], config) + rng.normal(
        0, 0.05, (len(library[::7]), 3, config.length)
    )
    expected = pipeline.predict_proba(X)
    got, distance = lean.posteriors(np.transpose(X, (0, 2, 1)))
    np.testing.assert_allclose(got, expected, atol=1e-12)
    assert list(lean.classes) == list(pipeline.classes_)
    assert (distance >= 0).all()
