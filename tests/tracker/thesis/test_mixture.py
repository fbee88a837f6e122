"""The PCA subspace and the GMM chosen by BIC."""

import numpy as np
import pytest

from tracker.thesis.mixture import fit_mixture_by_bic, fit_subspace


def test_bic_picks_the_true_number_of_components():
    rng = np.random.default_rng(0)
    centres = rng.uniform(-10, 10, (4, 3))
    samples = np.vstack([c + rng.standard_normal((250, 3)) for c in centres])
    mixture, bic = fit_mixture_by_bic(samples, range(2, 7), random_state=0)
    assert mixture.n_components == 4
    assert min(bic, key=bic.get) == 4 and set(bic) == set(range(2, 7))


def test_bic_refuses_impossible_counts():
    samples = np.random.default_rng(1).standard_normal((20, 2))
    with pytest.raises(ValueError, match="too few"):
        fit_mixture_by_bic(samples, [15])
    with pytest.raises(ValueError, match="positive"):
        fit_mixture_by_bic(samples, [0, 2])


def test_the_subspace_keeps_the_leading_directions_and_the_residual():
    rng = np.random.default_rng(2)
    latent = rng.standard_normal((3000, 2)) * [10.0, 3.0]
    basis = np.linalg.qr(rng.standard_normal((6, 6)))[0]
    states = 5.0 + latent @ basis[:, :2].T + 0.1 * rng.standard_normal((3000, 6))
    subspace = fit_subspace(states, 2)
    # the leading directions span the true ones
    overlap = np.linalg.svd(subspace.basis.T @ basis[:, :2], compute_uv=False)
    assert overlap.min() > 0.999
    assert subspace.explained > 0.999
    assert np.trace(subspace.residual) == pytest.approx(4 * 0.01, rel=0.1)
    round_trip = subspace.reconstruct(subspace.project(states))
    assert np.abs(round_trip - states).mean() < 0.1
    assert np.array_equal(fit_subspace(states, 2).basis, subspace.basis)  # deterministic
    with pytest.raises(ValueError, match="dimension"):
        fit_subspace(states, 7)
