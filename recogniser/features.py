"""Feature extraction by matrix decomposition of stacked trajectories (seed section 2.4).

Collections are arrays ``(n, d, l)``: n trajectories of d dimensions and l samples (a 2D
``(n, l)`` array is read as d = 1). All three extractors map a collection to a feature
matrix ``(n, n_features)``.

Proposed stacking (:class:`StackedPCA`, seed eqs 2.6-2.7)
    Put the n trajectories side by side as one ``l x nd`` matrix X, one column per
    trajectory dimension, centre each column, and take the SVD ``X = U S V*``. The first
    m columns of U are a temporal basis shared by every dimension; a trajectory x (``l x d``)
    becomes the ``m x d`` loading matrix ``y = U_1:m^T x``. Spatial differences between
    classes survive in the loadings, which is why this stacking separates flight behaviours.

Traditional stacking (:class:`VectorisedPCA`)
    Vectorise each trajectory to length ``l d``, stack as ``ld x n``, and project with the
    first m left singular vectors: ordinary PCA on flattened trajectories, the seed's baseline.

Canonical variates (:class:`CanonicalVariates`)
    Multi-class linear discriminant directions on the vectorised trajectories: maximise
    ``trace(W^T A W) / trace(W^T B W)`` (seed eq 2.3), A between-class and B within-class
    scatter, solved as the generalised eigenproblem ``A w = lambda (B + eps I) w``.

Centring (seed 2.5) is optional everywhere: it helped Auslan and hurt Japanese vowels.
"""

from __future__ import annotations

from numbers import Integral, Real

import numpy as np
import scipy.linalg
from sklearn.base import BaseEstimator, TransformerMixin, _fit_context
from sklearn.utils._param_validation import Interval
from sklearn.utils.extmath import svd_flip
from sklearn.utils.validation import check_is_fitted, validate_data

from . import kernel


def as_collection(X: np.ndarray) -> np.ndarray:
    """Return X as ``(n, d, l)`` floats: a 2D ``(n, l)`` input becomes ``(n, 1, l)``."""
    X = np.asarray(X, dtype=float)
    if X.ndim == 2:
        return X[:, None, :]
    if X.ndim != 3:
        raise ValueError(f"expected a collection (n, d, l) or (n, l), got shape {X.shape}")
    return X


def _validated(estimator: BaseEstimator, X: np.ndarray, reset: bool) -> np.ndarray:
    """scikit-learn input checks on the flattened collection, then back to ``(n, d, l)``."""
    if np.asarray(X).ndim == 3:
        n, d, l = np.shape(X)
        flat = validate_data(estimator, np.reshape(X, (n, d * l)), reset=reset)
        return flat.reshape(n, d, l)
    flat = validate_data(estimator, X, reset=reset)
    return flat[:, None, :]


class StackedPCA(TransformerMixin, BaseEstimator):
    """PCA on the seed's proposed stacking: a temporal basis shared by all dimensions.

    Parameters
    ----------
    n_modes : int, default=2
        Number m of temporal modes kept; the output has ``m * d`` features (the seed's
        "effective dimensionality", e.g. 6 for m = 2 on 3D flights).
    centre : bool, default=True
        Subtract each trajectory dimension's temporal mean before the SVD and before
        projecting (the seed's PCA; without it, its SVD variant).

    Attributes
    ----------
    components_ : ndarray of shape (n_modes, l)
        ``U_1:m^T``, the temporal modes.
    singular_values_ : ndarray of shape (n_modes,)
    n_channels_ : int
        d, the dimensions per trajectory seen in fit.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> X = rng.normal(size=(10, 3, 16))
    >>> StackedPCA(n_modes=2).fit_transform(X).shape
    (10, 6)
    """

    _parameter_constraints: dict = {
        "n_modes": [Interval(Integral, 1, None, closed="left")],
        "centre": ["boolean"],
    }

    def __init__(self, n_modes: int = 2, centre: bool = True):
        self.n_modes = n_modes
        self.centre = centre

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        X = _validated(self, X, reset=True)
        n, d, l = X.shape
        # l x nd: every dimension of every trajectory is one column.
        stacked = X.reshape(n * d, l).T
        if self.centre:
            stacked = stacked - stacked.mean(axis=0, keepdims=True)
        U, S, Vt = np.linalg.svd(stacked, full_matrices=False)
        U, _ = svd_flip(U, Vt)  # deterministic signs
        m = min(self.n_modes, U.shape[1])
        self.components_ = U[:, :m].T.copy()
        self.singular_values_ = S[:m].copy()
        self.n_channels_ = d
        return self

    def transform(self, X):
        check_is_fitted(self)
        return kernel.loadings(self.components_, _validated(self, X, reset=False), self.centre)

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.three_d_array = True
        return tags


class VectorisedPCA(TransformerMixin, BaseEstimator):
    """PCA on vectorised trajectories (the seed's "traditional stacking").

    Parameters
    ----------
    n_components : int, default=5
        Number of modes m kept (the output has m features).
    centre : bool, default=True
        Subtract the mean training vector (ordinary PCA); False gives a plain SVD.

    Attributes
    ----------
    components_ : ndarray of shape (n_components, l * d)
    mean_ : ndarray of shape (l * d,)
    """

    _parameter_constraints: dict = {
        "n_components": [Interval(Integral, 1, None, closed="left")],
        "centre": ["boolean"],
    }

    def __init__(self, n_components: int = 5, centre: bool = True):
        self.n_components = n_components
        self.centre = centre

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        X = _validated(self, X, reset=True)
        flat = X.reshape(X.shape[0], -1)
        self.mean_ = flat.mean(axis=0) if self.centre else np.zeros(flat.shape[1])
        U, S, Vt = np.linalg.svd((flat - self.mean_).T, full_matrices=False)
        U, _ = svd_flip(U, Vt)
        m = min(self.n_components, U.shape[1])
        self.components_ = U[:, :m].T.copy()
        self.singular_values_ = S[:m].copy()
        return self

    def transform(self, X):
        check_is_fitted(self)
        X = _validated(self, X, reset=False)
        flat = X.reshape(X.shape[0], -1)
        return (flat - self.mean_) @ self.components_.T

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.three_d_array = True
        return tags


class CanonicalVariates(TransformerMixin, BaseEstimator):
    """Canonical variates (multi-class LDA directions) on vectorised trajectories.

    Unlike scikit-learn's ``LinearDiscriminantAnalysis.transform``, more than ``C - 1``
    directions may be kept (the seed reports d = 6 for 5 quadrotor classes); directions past
    ``C - 1`` have near-zero between-class variance and are ordered by the eigenvalue.

    Parameters
    ----------
    n_components : int, default=4
    regularisation : float, default=1e-3
        ``eps`` added to the within-class scatter, relative to its mean diagonal, so that
        ``B`` is invertible when there are fewer samples than ``l d``.
    centre : bool, default=True

    Attributes
    ----------
    scalings_ : ndarray of shape (l * d, n_components)
        ``W``; features are ``(x - mean_) @ W``.
    """

    _parameter_constraints: dict = {
        "n_components": [Interval(Integral, 1, None, closed="left")],
        "regularisation": [Interval(Real, 0, None, closed="neither")],
        "centre": ["boolean"],
    }

    def __init__(self, n_components: int = 4, regularisation: float = 1e-3, centre: bool = True):
        self.n_components = n_components
        self.regularisation = regularisation
        self.centre = centre

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y=None):
        if y is None:
            raise ValueError(
                f"{type(self).__name__} requires y to be passed, but the target y is None"
            )
        X = _validated(self, X, reset=True)
        y = np.asarray(y)
        if y.shape[0] != X.shape[0]:
            raise ValueError(f"X has {X.shape[0]} samples but y has {y.shape[0]}")
        flat = X.reshape(X.shape[0], -1)
        self.mean_ = flat.mean(axis=0) if self.centre else np.zeros(flat.shape[1])
        centred = flat - self.mean_
        self.classes_ = np.unique(y)
        within = np.zeros((flat.shape[1], flat.shape[1]))
        between = np.zeros_like(within)
        grand = centred.mean(axis=0)
        for c in self.classes_:
            members = centred[y == c]
            mu = members.mean(axis=0)
            deviations = members - mu
            within += deviations.T @ deviations  # B += sum (x - mu_c)(x - mu_c)'
            between += len(members) * np.outer(mu - grand, mu - grand)  # A
        eps = self.regularisation * max(np.trace(within) / within.shape[0], 1e-12)
        values, vectors = scipy.linalg.eigh(between, within + eps * np.eye(within.shape[0]))
        order = np.argsort(values)[::-1][: self.n_components]
        self.eigenvalues_ = values[order]
        self.scalings_ = vectors[:, order]
        return self

    def transform(self, X):
        check_is_fitted(self)
        X = _validated(self, X, reset=False)
        return (X.reshape(X.shape[0], -1) - self.mean_) @ self.scalings_

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.input_tags.three_d_array = True
        tags.target_tags.required = True
        return tags
