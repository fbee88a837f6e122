"""The mixture Kalman filter on synthetic data drawn from its own model."""

import numpy as np
import pytest
from scipy.stats import chi2

from tracker.thesis.mkf import MixtureKalmanFilter, kalman_update, mixture_posterior
from tracker.thesis.ou import OUMixture

from .conftest import random_covariance


def _measure(rng, d=4, m=2):
    H = rng.standard_normal((m, d))
    return H, rng.standard_normal(m), 0.5 * np.eye(m)


def test_one_component_is_a_consistent_kalman_filter():
    """NEES and NIS of a one-component mixture (an exact Kalman filter) lie in their
    chi-square 99 % bounds, averaged over runs."""
    rng = np.random.default_rng(0)
    d, m, runs, steps = 4, 2, 40, 100
    motion = OUMixture(
        np.ones(1), np.zeros((1, d)), random_covariance(rng, d)[None], np.array([0.9]), 0.5, 1.0
    )
    H, b, R = _measure(rng, d, m)
    nees = np.zeros(steps)
    nis = np.zeros(steps)
    for _ in range(runs):
        truth, _ = motion.simulate(steps, rng, component=0)
        kf = MixtureKalmanFilter(motion, 1, rng)
        for t, x in enumerate(truth):
            kf.predict(1.0 if t else 0.0)
            y = H @ x + b + rng.multivariate_normal(np.zeros(m), R)
            S = H @ kf.covariances[0] @ H.T + R
            e = y - H @ kf.means[0] - b
            nis[t] += e @ np.linalg.solve(S, e) / runs
            kf.update(y, H, b, R)
            error = x - kf.means[0]
            nees[t] += error @ np.linalg.solve(kf.covariances[0], error) / runs
    low, high = chi2.ppf([0.005, 0.995], runs * d) / runs
    assert low < nees.mean() < high  # the mean over time of the run-averaged NEES
    assert np.mean((nees > low) & (nees < high)) > 0.9
    low, high = chi2.ppf([0.005, 0.995], runs * m) / runs
    assert np.mean((nis > low) & (nis < high)) > 0.9


def test_the_filter_beats_the_measurement_noise_and_the_static_prior(three_components):
    rng = np.random.default_rng(1)
    motion = three_components
    H, b, _ = _measure(rng, 4, 3)
    R = 1.0 * np.eye(3)
    filtered, static, raw = [], [], []
    for _ in range(8):
        truth, _ = motion.simulate(300, rng)
        mkf = MixtureKalmanFilter(motion, 200, rng)
        for t, x in enumerate(truth):
            y = H @ x + b + rng.standard_normal(3)
            mkf.predict(motion.frame_period if t else 0.0)
            mkf.update(y, H, b, R)
            filtered.append(H @ (mkf.estimate()[0] - x))
            static.append(H @ (mixture_posterior(motion, y, H, b, R)[0] - x))
            raw.append(y - b - H @ x)
    rmse = {
        k: np.sqrt(np.mean(np.square(v))) for k, v in [("f", filtered), ("s", static), ("r", raw)]
    }
    assert rmse["f"] < 0.6 * rmse["r"]  # far below the measurement noise (1.0)
    assert rmse["f"] < 0.8 * rmse["s"]  # and below the same prior without dynamics


def test_missing_measurements_predict_only_and_nothing_turns_nan(three_components):
    rng = np.random.default_rng(2)
    mkf = MixtureKalmanFilter(three_components, 50, rng)
    empty = np.zeros(0)
    for _ in range(2000):  # a minute with nothing measured: back to the prior, no blow-up
        mkf.predict(1 / 30)
        assert mkf.update(empty, np.zeros((0, 4)), empty, np.zeros((0, 0))) == 0.0
    mean, covariance = mkf.estimate()
    assert np.isfinite(mean).all() and np.isfinite(covariance).all()
    prior_mean = three_components.weights @ three_components.means
    assert np.linalg.norm(mean - prior_mean) < 3.0
    assert np.all(np.linalg.eigvalsh(covariance) > 0)


def test_kalman_update_is_the_textbook_one():
    rng = np.random.default_rng(3)
    m0, P0 = rng.standard_normal(3), random_covariance(rng, 3)
    H, b, R = _measure(rng, 3, 2)
    y = rng.standard_normal(2)
    means, covs, loglik = kalman_update(m0[None], P0[None], y, H, b, R)
    S = H @ P0 @ H.T + R
    K = P0 @ H.T @ np.linalg.inv(S)
    assert np.allclose(means[0], m0 + K @ (y - H @ m0 - b))
    assert np.allclose(covs[0], (np.eye(3) - K @ H) @ P0)
    e = y - H @ m0 - b
    expected = -0.5 * (e @ np.linalg.solve(S, e) + np.log(np.linalg.det(2 * np.pi * S)))
    assert loglik[0] == pytest.approx(expected)


def test_resampling_keeps_the_particle_count_and_normalised_weights(three_components):
    rng = np.random.default_rng(4)
    mkf = MixtureKalmanFilter(three_components, 64, rng)
    H, b, R = _measure(rng, 4, 2)
    for _ in range(30):
        mkf.predict(1 / 30)
        mkf.update(rng.standard_normal(2) * 5, H, b, R)
        assert len(mkf.means) == 64
        assert np.exp(mkf.log_weights).sum() == pytest.approx(1.0)
    with pytest.raises(ValueError, match="particle"):
        MixtureKalmanFilter(three_components, 0, rng)
