"""The mixture of OU processes: stationarity, the ML rate (cubic) and sticky switching."""

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from tracker.thesis.ou import (
    OUMixture,
    fit_rate,
    fit_stay,
    rate_cubic,
    rate_log_likelihood,
)


def _pairs(mixture: OUMixture, k: int, n: int, rng) -> tuple[np.ndarray, np.ndarray]:
    """``n`` independent pairs of one component: the first drawn from its stationary law."""
    chol = np.linalg.cholesky(mixture.covariances[k])
    d, g = mixture.dim, mixture.rates[k]
    first = mixture.means[k] + rng.standard_normal((n, d)) @ chol.T
    noise = np.sqrt(1 - g * g) * rng.standard_normal((n, d)) @ chol.T
    return first, g * first + (1 - g) * mixture.means[k] + noise


@pytest.mark.parametrize("k", [0, 2])
def test_a_long_chain_has_the_component_as_its_stationary_law(three_components, k):
    poses, labels = three_components.simulate(40_000, np.random.default_rng(1), component=k)
    assert (labels == k).all()
    mean, covariance = three_components.means[k], three_components.covariances[k]
    # correlated samples: tolerance from the effective sample size, n (1 - g) / (1 + g)
    g = three_components.rates[k]
    effective = len(poses) * (1 - g) / (1 + g)
    spread = np.sqrt(np.diag(covariance))
    assert np.all(np.abs(poses.mean(axis=0) - mean) < 5 * spread / np.sqrt(effective))
    relative = np.abs(np.cov(poses, rowvar=False) - covariance) / np.outer(spread, spread)
    assert relative.max() < 0.12


def test_the_ml_rate_recovers_a_known_rate(three_components):
    rng = np.random.default_rng(2)
    for k in range(3):
        first, second = _pairs(three_components, k, 20_000, rng)
        g = fit_rate(first, second, three_components.means[k], three_components.covariances[k])
        assert g == pytest.approx(three_components.rates[k], abs=0.005)


def test_weights_select_the_component_the_pairs_came_from(three_components):
    rng = np.random.default_rng(3)
    a0, b0 = _pairs(three_components, 0, 5000, rng)
    a2, b2 = _pairs(three_components, 2, 5000, rng)
    first, second = np.vstack([a0, a2]), np.vstack([b0, b2])
    weights = np.r_[np.zeros(5000), np.ones(5000)]
    g = fit_rate(first, second, three_components.means[2], three_components.covariances[2], weights)
    assert g == pytest.approx(0.8, abs=0.01)
    with pytest.raises(ValueError, match="no weight"):
        fit_rate(first, second, three_components.means[2], np.eye(4), np.zeros(10_000))


def test_the_cubic_root_is_the_numeric_maximum_of_the_likelihood(three_components):
    rng = np.random.default_rng(4)
    first, second = _pairs(three_components, 1, 300, rng)  # few pairs: a noisy, skewed L
    mean, cov = three_components.means[1], three_components.covariances[1]
    cubic = fit_rate(first, second, mean, cov)
    numeric = minimize_scalar(
        lambda g: -rate_log_likelihood(g, first, second, mean, cov),
        bounds=(-0.999999, 0.999999),
        method="bounded",
        options={"xatol": 1e-10},
    ).x
    assert cubic == pytest.approx(numeric, abs=1e-6)
    # and it is a root of the cubic, which is the derivative's numerator
    assert abs(np.polyval(rate_cubic(first, second, mean, cov), cubic)) < 1e-6 * len(first)


def test_pairs_that_do_not_move_give_a_rate_at_the_edge():
    rng = np.random.default_rng(5)
    still = rng.standard_normal((50, 3))
    g = fit_rate(still, still.copy(), np.zeros(3), np.eye(3))
    assert 0.999 < g < 1.0


def test_stay_is_recovered_from_simulated_indicators(three_components):
    _, labels = three_components.simulate(30_000, np.random.default_rng(6))
    stay = fit_stay(labels[:-1], labels[1:], three_components.weights)
    assert stay == pytest.approx(three_components.stay, abs=0.01)


def test_rates_at_another_frame_period_compose(three_components):
    twice = three_components.rates_for(2 * three_components.frame_period)
    assert np.allclose(twice, three_components.rates**2)
    assert np.allclose(three_components.rates_for(0.0), 1.0)
    assert three_components.stay_for(3 * three_components.frame_period) == pytest.approx(
        three_components.stay**3
    )
