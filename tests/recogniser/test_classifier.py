"""KNN with Bayesian bias compensation, and the lean numpy route that must agree with it."""

import numpy as np
import pytest
from sklearn.metrics import balanced_accuracy_score, recall_score

from recogniser.classifier import BiasCompensatedKNN
from recogniser.model import BehaviourModel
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


def test_behaviour_model_agrees_with_the_estimator(fitted, library):
    pipeline, config = fitted
    model = BehaviourModel.from_pipeline(pipeline)
    rng = np.random.default_rng(7)
    X = prepare_flights(library[::7], config) + rng.normal(
        0, 0.05, (len(library[::7]), 3, config.length)
    )
    scores = model.score(np.transpose(X, (0, 2, 1)))
    np.testing.assert_allclose(scores.posterior, pipeline.predict_proba(X), atol=1e-12)
    assert list(model.classes) == list(pipeline.classes_)
    # The novelty distances are the plain Euclidean distances to each class's nearest flight.
    features = pipeline.named_steps["features"].transform(X)
    codes = model.training_codes
    for c in range(len(model.classes)):
        members = model.training_features[codes == c]
        expected = np.linalg.norm(features[:, None, :] - members[None], axis=2).min(axis=1)
        np.testing.assert_allclose(scores.nearest[:, c], expected, atol=1e-9)


def test_bias_compensation_on_an_example_worked_by_hand():
    """Four points on a line, k = 1, n_eff = 3, smoothing 1, uniform priors.

    Leave-one-out nearest neighbours: 0.0 -> 1.0 (a), 1.0 -> 0.0 (a, 1 < 1.5),
    2.5 -> 1.0 (a, 1.5 < 2), 4.5 -> 2.5 (b). Counts: a [2, 0], b [1, 1]; plus 0.5 each:
    P(j | a) = [5/6, 1/6], P(j | b) = [1/2, 1/2].
    A query whose neighbour is an a: P(a | o) = (5/6)^3 / ((5/6)^3 + (1/2)^3) = 125/152.
    A query whose neighbour is a b: P(b | o) = (1/2)^3 / ((1/6)^3 + (1/2)^3) = 27/28.
    """
    X = np.array([[0.0], [1.0], [2.5], [4.5]])
    knn = BiasCompensatedKNN(n_neighbors=1, smoothing=1.0, effective_votes=3.0)
    knn.fit(X, ["a", "a", "b", "b"])
    np.testing.assert_allclose(knn.vote_likelihood_, [[5 / 6, 1 / 6], [1 / 2, 1 / 2]])
    np.testing.assert_allclose(knn.neighbour_distance_, [1.0, 1.0, 1.5, 2.0])
    posterior = knn.predict_proba([[0.2], [4.0]])
    np.testing.assert_allclose(posterior[0], [125 / 152, 27 / 152])
    np.testing.assert_allclose(posterior[1], [1 / 28, 27 / 28])
    # Plain voting says 1.0 for both; compensated, an "a" vote is the weaker evidence
    # because b samples often have a neighbours too.
    plain = BiasCompensatedKNN(n_neighbors=1, compensate=False).fit(X, ["a", "a", "b", "b"])
    np.testing.assert_allclose(plain.predict_proba([[0.2], [4.0]]), [[1, 0], [0, 1]])


def test_no_smoothing_is_refused_because_it_gives_nan_posteriors():
    # Two classes far apart, k = 2: leave-one-out votes never cross, so P(j | c) = 0 off the
    # diagonal; without smoothing a query with one vote for each is -inf under both: NaN.
    X = np.array([[0.0], [0.1], [0.2], [5.0], [5.1], [5.2]])
    y = np.array(["hover"] * 3 + ["land"] * 3)
    with pytest.raises(ValueError, match="smoothing"):
        BiasCompensatedKNN(n_neighbors=2, smoothing=0.0).fit(X, y)
    posterior = BiasCompensatedKNN(n_neighbors=2, smoothing=1e-6).fit(X, y).predict_proba([[2.6]])
    assert np.isfinite(posterior).all()
    np.testing.assert_allclose(posterior.sum(axis=1), 1.0)
