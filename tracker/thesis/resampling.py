"""Particle resampling as small pure functions (filterpy's ``monte_carlo.resampling`` style,
with the generator passed in rather than a global one).

Systematic resampling draws one uniform offset ``u ~ U[0, 1)`` and takes the particles at
the positions ``(i + u) / N`` of the weights' cumulative sum: each particle ``j`` is copied
``floor(N w_j)`` or ``ceil(N w_j)`` times, the lowest variance of the usual schemes.
"""

from __future__ import annotations

import numpy as np


def normalise_log_weights(log_weights: np.ndarray) -> np.ndarray:
    """Weights summing to one from log-weights (stable for any common offset)."""
    log_weights = np.asarray(log_weights, float)
    weights = np.exp(log_weights - log_weights.max())
    return weights / weights.sum()


def effective_sample_size(weights: np.ndarray) -> float:
    """``1 / sum w_i^2`` of normalised weights: N for equal weights, 1 for a single one."""
    weights = np.asarray(weights, float)
    return float(1.0 / np.dot(weights, weights))


def systematic_resample(weights: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Indices ``(N,)`` of the particles to keep, sorted, for normalised ``weights (N,)``."""
    weights = np.asarray(weights, float)
    n = len(weights)
    positions = (np.arange(n) + rng.random()) / n
    cumulative = np.cumsum(weights)
    cumulative[-1] = 1.0  # guard against round-off leaving the last position uncovered
    return np.searchsorted(cumulative, positions, side="right")
