"""Systematic resampling and the effective sample size."""

import numpy as np
import pytest

from tracker.thesis.resampling import (
    effective_sample_size,
    normalise_log_weights,
    systematic_resample,
)


def test_each_particle_is_copied_floor_or_ceil_of_n_times_its_weight():
    rng = np.random.default_rng(0)
    for _ in range(50):
        weights = rng.dirichlet(np.full(40, 0.3))
        keep = systematic_resample(weights, rng)
        counts = np.bincount(keep, minlength=40)
        assert counts.sum() == 40
        expected = 40 * weights
        assert np.all(counts >= np.floor(expected) - 1e-9)
        assert np.all(counts <= np.ceil(expected) + 1e-9)
        assert np.all(np.diff(keep) >= 0)


def test_equal_weights_keep_every_particle_once_and_one_weight_keeps_only_it():
    rng = np.random.default_rng(1)
    assert np.array_equal(systematic_resample(np.full(8, 1 / 8), rng), np.arange(8))
    single = np.zeros(8)
    single[5] = 1.0
    assert np.array_equal(systematic_resample(single, rng), np.full(8, 5))


def test_zero_weight_particles_are_never_kept():
    rng = np.random.default_rng(2)
    weights = np.array([0.0, 0.5, 0.0, 0.5, 0.0])
    for _ in range(20):
        assert set(systematic_resample(weights, rng)) <= {1, 3}


def test_the_counts_are_unbiased():
    rng = np.random.default_rng(3)
    weights = np.array([0.05, 0.1, 0.15, 0.3, 0.4])
    counts = np.zeros(5)
    for _ in range(4000):
        counts += np.bincount(systematic_resample(weights, rng), minlength=5)
    assert np.allclose(counts / counts.sum(), weights, atol=0.005)


def test_effective_sample_size_and_log_weights():
    assert effective_sample_size(np.full(10, 0.1)) == pytest.approx(10)
    assert effective_sample_size(np.r_[1.0, np.zeros(9)]) == pytest.approx(1)
    weights = normalise_log_weights(np.array([-1000.0, -1000.0 + np.log(3)]))
    assert np.allclose(weights, [0.25, 0.75])
