"""K-nearest-neighbour voting on loadings, with Bayesian bias compensation (seed 3.3-3.4).

The seed observes that loading features "are biased in that they are better suited to
classifying certain behaviours", and that "a Bayesian update step accounting for the
geometry of training features compensates for this"; it does not give the update. Ours:

* The KNN vote is an observation ``o``: the fractions ``v_j`` of the k neighbours that belong
  to each class j.
* The training geometry gives the likelihood of that observation under each true class: a
  leave-one-out KNN pass over the training set estimates ``P(j | c)``, how often a neighbour
  of a class-c sample belongs to class j (Dirichlet-smoothed). A class whose samples are
  spread wide, or that sits beside a dense class, collects few of its own votes; its row
  says so.
* The k neighbours' labels are draws from ``P(j | c)``, but neighbours are not independent
  of each other, so the k votes count as ``effective_votes`` independent observations:
  ``log P(o | c) = n_eff sum_j v_j log P(j | c)``. The posterior is
  ``P(c | o) ∝ P(o | c) P(c)`` with uniform priors by default (a behaviour library's class
  sizes are a choice of whoever recorded it, not the user's intent). With uniform priors
  ``n_eff`` changes only how confident the posterior is, never its argmax; 1 made 7-of-9
  votes for one of two confusable classes read as 0.5, k (fully independent votes) as
  0.998; the default 3 (about sqrt(k) for k = 9) sits between.

Without compensation, ``predict_proba`` is the plain vote fractions. Either way the
classifier is a scikit-learn estimator; :mod:`recogniser.model` holds the same model as arrays for
the per-frame stream; both compute votes with :mod:`recogniser.kernel`.
"""

from __future__ import annotations

from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator, ClassifierMixin, _fit_context
from sklearn.utils._param_validation import Interval, StrOptions
from sklearn.utils.multiclass import check_classification_targets
from sklearn.utils.validation import check_is_fitted, validate_data

from . import kernel


class BiasCompensatedKNN(ClassifierMixin, BaseEstimator):
    """KNN classifier whose votes are corrected by a Bayesian update on training geometry.

    Parameters
    ----------
    n_neighbors : int, default=9
        k; the seed's quadrotor result used k = 9.
    compensate : bool, default=True
        Apply the Bayesian bias compensation; False is plain KNN voting.
    priors : {"uniform", "empirical"} or array-like of shape (n_classes,), default="uniform"
        Class priors ``P(c)`` for the update.
    smoothing : float, default=1.0
        Dirichlet pseudo-count spread over the classes in each row of ``P(j | c)``, so that
        no vote is ever impossible under any class. It must be positive: with 0, a vote for
        a class that no leave-one-out neighbour of c ever gave has ``log P(j | c) = -inf``
        under every c, and the posterior is NaN.
    effective_votes : float, default=3.0
        How many independent observations the k votes are worth (``n_eff`` above).

    Attributes
    ----------
    classes_ : ndarray of shape (n_classes,)
    vote_likelihood_ : ndarray of shape (n_classes, n_classes)
        ``P(j | c)`` from leave-one-out voting on the training set (rows sum to 1).
    log_prior_ : ndarray of shape (n_classes,)
    training_features_ : ndarray of shape (n_samples, n_features)
    training_codes_ : ndarray of shape (n_samples,)
        Class index of each training sample.
    neighbour_distance_ : ndarray of shape (n_samples,)
        Leave-one-out distance of each training sample to its nearest neighbour (the scale
        against which the stream judges a window "far from every behaviour").

    Examples
    --------
    >>> X = np.array([[0.0], [0.1], [0.2], [5.0], [5.1], [5.2]])
    >>> y = np.array(["hover", "hover", "hover", "land", "land", "land"])
    >>> BiasCompensatedKNN(n_neighbors=3).fit(X, y).predict([[0.05], [4.9]]).tolist()
    ['hover', 'land']
    """

    _parameter_constraints: dict = {
        "n_neighbors": [Interval(Integral, 1, None, closed="left")],
        "compensate": ["boolean"],
        "priors": [StrOptions({"uniform", "empirical"}), "array-like"],
        "smoothing": [Interval(Real, 0, None, closed="neither")],
        "effective_votes": [Interval(Real, 0, None, closed="neither")],
    }

    def __init__(
        self,
        n_neighbors: int = 9,
        compensate: bool = True,
        priors="uniform",
        smoothing: float = 1.0,
        effective_votes: float = 3.0,
    ):
        self.n_neighbors = n_neighbors
        self.compensate = compensate
        self.priors = priors
        self.smoothing = smoothing
        self.effective_votes = effective_votes

    @_fit_context(prefer_skip_nested_validation=True)
    def fit(self, X, y):
        X, y = validate_data(self, X, y)
        check_classification_targets(y)
        self.classes_, codes = np.unique(y, return_inverse=True)
        n_classes = len(self.classes_)
        self.training_features_ = X
        self.training_codes_ = codes
        self.k_ = min(self.n_neighbors, X.shape[0])

        # Leave-one-out votes: each sample's k nearest others (itself excluded).
        n = X.shape[0]
        k_loo = min(self.k_, n - 1)
        counts = np.zeros((n_classes, n_classes))
        self.neighbour_distance_ = np.full(n, np.inf)
        for start in range(0, n, 1024):
            block = np.arange(start, min(start + 1024, n))
            squared = kernel.squared_distances(X[block], X)
            squared[np.arange(block.size), block] = np.inf
            if k_loo == 0:
                continue
            self.neighbour_distance_[block] = np.sqrt(squared.min(axis=1))
            loo = kernel.votes(kernel.nearest(squared, k_loo), codes, n_classes)
            np.add.at(counts, codes[block], loo)
        counts += self.smoothing / n_classes
        rows = counts.sum(axis=1, keepdims=True)
        self.vote_likelihood_ = counts / np.where(rows > 0, rows, 1.0)
        self.log_prior_ = np.log(self._prior(codes, n_classes))
        return self

    def _prior(self, codes: np.ndarray, n_classes: int) -> np.ndarray:
        if isinstance(self.priors, str):
            if self.priors == "uniform":
                return np.full(n_classes, 1.0 / n_classes)
            return np.bincount(codes, minlength=n_classes) / codes.size
        prior = np.asarray(self.priors, dtype=float)
        if prior.shape != (n_classes,) or (prior <= 0).any():
            raise ValueError(f"priors must be {n_classes} positive numbers, got {prior}")
        return prior / prior.sum()

    def votes(self, X) -> np.ndarray:
        """Fractions ``(n, n_classes)`` of the k nearest training samples in each class."""
        check_is_fitted(self)
        X = validate_data(self, X, reset=False)
        return kernel.knn_votes(
            X, self.training_features_, self.training_codes_, self.k_, len(self.classes_)
        )

    def predict_proba(self, X) -> np.ndarray:
        check_is_fitted(self)
        votes = self.votes(X)
        if not self.compensate:
            return votes
        return compensated_posterior(
            votes, self.effective_votes * np.log(self.vote_likelihood_), self.log_prior_
        )

    def predict(self, X) -> np.ndarray:
        check_is_fitted(self)
        return self.classes_[np.argmax(self.predict_proba(X), axis=1)]


def compensated_posterior(
    votes: np.ndarray, log_likelihood: np.ndarray, log_prior: np.ndarray
) -> np.ndarray:
    """``P(c | v) ∝ P(c) exp(sum_j v_j L[c, j])`` for vote fractions ``v (n, C)``.

    ``L`` is ``n_eff log P(j | c)``, already weighted by the effective number of votes.
    """
    # log P(o | c) = v @ log P(j | c)^T
    log_post = votes @ log_likelihood.T + log_prior
    log_post -= log_post.max(axis=1, keepdims=True)
    post = np.exp(log_post)
    return post / post.sum(axis=1, keepdims=True)
