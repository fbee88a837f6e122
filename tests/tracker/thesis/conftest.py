"""Fixtures of the pose model tests: a small model trained on two MSRC-12 training people."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from tracker.thesis import TrainingConfig, train_model
from tracker.thesis.ou import OUMixture


@pytest.fixture(scope="session")
def msrc12(shared_data):
    return shared_data / "MSRC12"


@pytest.fixture(scope="session")
def small_model(msrc12):
    """Two training people, two sequences each, the small config: about two seconds."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return train_model(
            msrc12, TrainingConfig.small(), subjects=("p01", "p02"), limit_per_subject=2
        )


def random_covariance(rng: np.random.Generator, d: int, scale: float = 1.0) -> np.ndarray:
    A = rng.standard_normal((d, d))
    return scale * (A @ A.T / d + 0.2 * np.eye(d))


@pytest.fixture
def three_components() -> OUMixture:
    """A known 3-component OU mixture in 4 dimensions, well separated."""
    rng = np.random.default_rng(7)
    means = np.array([[0.0, 0, 0, 0], [8, 0, 3, 0], [0, 8, -3, 4]])
    covariances = np.stack([random_covariance(rng, 4) for _ in range(3)])
    return OUMixture(
        np.array([0.5, 0.3, 0.2]), means, covariances, np.array([0.9, 0.95, 0.8]), 0.97, 1 / 30
    )
