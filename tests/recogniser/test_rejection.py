"""The learnt rejection: stored trees give the fitted model's probabilities exactly."""

import numpy as np
import pytest
from sklearn.ensemble import HistGradientBoostingClassifier

from recogniser.rejection import FORMAT, MimeRejection, Trees
from recogniser.window_features import FEATURES


def _data(n=2000, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(n, len(FEATURES)))
    y = (X[:, 2] + X[:, 5] ** 2 + 0.3 * rng.normal(size=n)) > 1.0
    return X, y


def _reference(X, y, n_trees, depth):
    return HistGradientBoostingClassifier(
        max_iter=n_trees,
        learning_rate=0.1,
        max_depth=depth,
        max_leaf_nodes=None,
        early_stopping=False,
        random_state=0,
    ).fit(X, y)


def test_the_stored_trees_are_the_fitted_ensemble():
    X, y = _data()
    rejection = MimeRejection.fit(X, ["hover"] * len(y), y, n_trees=40)
    expected = _reference(X, y, 40, 4).predict_proba(X)[:, 1]
    np.testing.assert_allclose(rejection.probabilities(X, "hover"), expected, atol=1e-12)
    # and through the parameters file's format
    stored = MimeRejection.from_dict(rejection.as_dict(X[:3], ["hover"] * 3))
    np.testing.assert_allclose(stored.probabilities(X, "hover"), expected, atol=1e-12)
    assert stored.probability(X[0], "hover") == pytest.approx(expected[0], abs=1e-12)


def test_trees_of_any_depth_give_the_fitted_ensemble():
    X, y = _data(800, seed=1)
    for depth in (2, 3, 5):
        rejection = MimeRejection.fit(X, ["land"] * len(y), y, n_trees=20, depth=depth)
        assert rejection.trees["land"].depth == depth
        np.testing.assert_allclose(
            rejection.probabilities(X, "land"),
            _reference(X, y, 20, depth).predict_proba(X)[:, 1],
            atol=1e-12,
        )


def test_a_behaviour_without_trees_is_never_rejected():
    X, y = _data(500)
    rejection = MimeRejection.fit(X, ["hover"] * len(y), y, n_trees=5)
    assert rejection.probability(X[0], "bob") == 1.0


def test_bad_parameters_are_refused():
    X, y = _data(300)
    with pytest.raises(ValueError, match="both"):
        MimeRejection.fit(X, ["hover"] * len(y), np.ones(len(y), bool))
    with pytest.raises(ValueError, match="features"):
        MimeRejection(("a", "b"), {})
    tree = dict(feature=np.zeros((1, 7)), threshold=np.zeros((1, 7)), leaf=np.zeros((1, 8)))
    with pytest.raises(ValueError, match="feature"):
        Trees(**{**tree, "feature": np.full((1, 7), len(FEATURES))})
    with pytest.raises(ValueError, match=r"2\\^D - 1"):
        Trees(**{**tree, "feature": np.zeros((1, 6)), "threshold": np.zeros((1, 6))})
    with pytest.raises(ValueError, match="leaf"):
        Trees(**{**tree, "leaf": np.full((1, 8), np.nan)})
    with pytest.raises(ValueError, match="baseline"):
        Trees(**tree, baseline=float("inf"))


def test_parameters_that_do_not_match_the_code_are_refused_with_the_command_to_refit():
    X, y = _data(300)
    parameters = MimeRejection.fit(X, ["hover"] * len(y), y, n_trees=5).as_dict(
        X[:2], ["hover"] * 2
    )
    renamed = {**parameters, "features": [*parameters["features"][:-1], "an old feature"]}
    with pytest.raises(ValueError, match=r"evaluation\.fit_rejection"):
        MimeRejection.from_dict(renamed)
    with pytest.raises(ValueError, match="format"):
        MimeRejection.from_dict({**parameters, "format": FORMAT - 1})
    # a probe the trees no longer reproduce: the file is not the fit it says it is
    probe = {**parameters["probes"][0], "probability": parameters["probes"][0]["probability"] / 2}
    with pytest.raises(ValueError, match="reproduce"):
        MimeRejection.from_dict({**parameters, "probes": [probe]})
    with pytest.raises(ValueError, match="threshold"):
        MimeRejection.from_dict({**parameters, "threshold": 1.5})
