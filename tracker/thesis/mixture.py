"""The PCA subspace the poses are tracked in, and the Gaussian mixture prior fitted in it.

Model
-----
A pose state ``x`` (21 values, :mod:`.layout`) is ``x = m + W s + e``: ``m`` the mean of
the training states, ``W`` (21 x d) the leading ``d`` principal directions, ``s`` the
pose's coordinates in the subspace (what the filter tracks) and ``e`` the residual, which
the subspace drops. The residual's covariance (:attr:`Subspace.residual`) is kept: the
filter adds its measured rows to the measurement noise, so the pixels it cannot explain
are not forced onto the subspace coordinates.

The prior on ``s`` is a Gaussian mixture ``sum_k pi_k N(mu_k, Sigma_k)`` fitted by EM
(scikit-learn's :class:`~sklearn.mixture.GaussianMixture`, full covariances), its number
of components chosen by the Bayesian information criterion over a range
(:func:`fit_mixture_by_bic`; the thesis's figure 4.3 does the same).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from sklearn.mixture import GaussianMixture


@dataclass(frozen=True)
class Subspace:
    """``x = mean + basis @ s + residual`` (see the module docstring).

    Attributes
    ----------
    mean : array (D,)
    basis : array (D, d)
        Orthonormal columns, by decreasing variance.
    variances : array (d,)
        Variance of the training states along each column.
    residual : array (D, D)
        Covariance of the part of the training states outside the subspace.
    """

    mean: np.ndarray
    basis: np.ndarray
    variances: np.ndarray
    residual: np.ndarray

    @property
    def dim(self) -> int:
        return self.basis.shape[1]

    @property
    def explained(self) -> float:
        """Fraction of the training variance inside the subspace."""
        kept = float(self.variances.sum())
        return kept / (kept + float(np.trace(self.residual)))

    def project(self, states: np.ndarray) -> np.ndarray:
        """Subspace coordinates ``(..., d)`` of states ``(..., D)``."""
        return (np.asarray(states, float) - self.mean) @ self.basis

    def reconstruct(self, coordinates: np.ndarray) -> np.ndarray:
        """States ``(..., D)`` of subspace coordinates ``(..., d)``."""
        return self.mean + np.asarray(coordinates, float) @ self.basis.T


def fit_subspace(states: np.ndarray, dim: int) -> Subspace:
    """The ``dim`` leading principal directions of ``states (n, D)``.

    Eigenvectors of the sample covariance; each column's sign is fixed so its largest
    entry is positive, so the same data always gives the same basis.
    """
    states = np.asarray(states, float)
    if not 1 <= dim <= states.shape[1]:
        raise ValueError(f"subspace dimension must be in 1..{states.shape[1]}, got {dim}")
    mean = states.mean(axis=0)
    covariance = np.cov(states - mean, rowvar=False)
    values, vectors = np.linalg.eigh(covariance)
    order = np.argsort(values)[::-1]
    values, vectors = values[order], vectors[:, order]
    signs = np.sign(vectors[np.abs(vectors).argmax(axis=0), np.arange(vectors.shape[1])])
    vectors = vectors * signs
    dropped = vectors[:, dim:]
    residual = dropped @ np.diag(np.clip(values[dim:], 0.0, None)) @ dropped.T
    return Subspace(mean, vectors[:, :dim], np.clip(values[:dim], 0.0, None), residual)


def fit_mixture_by_bic(
    samples: np.ndarray,
    n_components: Sequence[int],
    *,
    random_state: int = 0,
    max_iter: int = 200,
    reg_covar: float = 1e-3,
) -> tuple[GaussianMixture, dict[int, float]]:
    """Fit a full-covariance GMM by EM for each count in ``n_components``; keep the best BIC.

    Parameters
    ----------
    samples : array (n, d)
    n_components : sequence of int
        The counts tried (e.g. ``range(5, 36, 5)``).
    random_state : int
        Seeds every fit's k-means initialisation.
    reg_covar : float
        Added to each covariance's diagonal (subspace units, px^2): keeps thin components
        (a joint held against a limit) invertible in the filter.

    Returns
    -------
    mixture : GaussianMixture
        The fit with the lowest BIC.
    bic : dict
        Count -> BIC of every fit (lower is better).
    """
    counts = sorted({int(k) for k in n_components})
    if not counts or counts[0] < 1:
        raise ValueError(f"component counts must be positive, got {list(n_components)}")
    if len(samples) < 2 * counts[-1]:
        raise ValueError(f"{len(samples)} samples are too few for {counts[-1]} components")
    best: GaussianMixture | None = None
    bic: dict[int, float] = {}
    for count in counts:
        mixture = GaussianMixture(
            count,
            covariance_type="full",
            max_iter=max_iter,
            reg_covar=reg_covar,
            random_state=random_state,
        ).fit(samples)
        bic[count] = float(mixture.bic(samples))
        if best is None or bic[count] < bic[best.n_components]:
            best = mixture
    assert best is not None
    return best, bic
