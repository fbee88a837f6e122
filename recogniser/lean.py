"""The fitted recogniser in plain numpy, for the per-frame stream.

A scikit-learn ``predict_proba`` call on one sample costs about 1 ms, nearly all of it call
overhead (measured here, see the notes); the same projection and brute-force k-NN in numpy
costs microseconds. :class:`LeanModel` copies the fitted arrays out of the pipeline of
:func:`recogniser.pipeline.make_classifier` and evaluates the same model: a test pins that
its posteriors equal the estimator's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from sklearn.pipeline import Pipeline

from .classifier import BiasCompensatedKNN, compensated_posterior
from .features import StackedPCA


@dataclass(frozen=True)
class LeanModel:
    """Stacked-PCA projection + (bias-compensated) k-NN as arrays.

    Attributes
    ----------
    classes : tuple of str
    components : ndarray (m, l)
        The temporal modes ``U_1:m^T``.
    centre : bool
    training_features : ndarray (n, m * d)
    training_codes : ndarray (n,)
    k : int
    log_likelihood : ndarray (C, C) or None
        ``n_eff log P(j | c)``; None for plain voting.
    log_prior : ndarray (C,)
    typical_distance : float
        Median leave-one-out nearest-neighbour distance within the library.
    """

    classes: tuple[str, ...]
    components: np.ndarray
    centre: bool
    training_features: np.ndarray
    training_codes: np.ndarray
    k: int
    log_likelihood: np.ndarray | None
    log_prior: np.ndarray
    typical_distance: float

    @classmethod
    def from_pipeline(cls, pipeline: Pipeline) -> LeanModel:
        features: StackedPCA = pipeline.named_steps["features"]
        knn: BiasCompensatedKNN = pipeline.named_steps["knn"]
        return cls(
            classes=tuple(str(c) for c in knn.classes_),
            components=features.components_.copy(),
            centre=features.centre,
            training_features=knn.training_features_.copy(),
            training_codes=knn.training_codes_.copy(),
            k=knn.k_,
            log_likelihood=(
                knn.effective_votes * np.log(knn.vote_likelihood_) if knn.compensate else None
            ),
            log_prior=knn.log_prior_.copy(),
            typical_distance=float(np.median(knn.neighbour_distance_)),
        )

    @property
    def length(self) -> int:
        return int(self.components.shape[1])

    def loadings(self, paths: np.ndarray) -> np.ndarray:
        """Features ``(n, m * d)`` of paths ``(n, l, d)``."""
        if self.centre:
            paths = paths - paths.mean(axis=1, keepdims=True)
        return np.einsum("ml,nld->nmd", self.components, paths).reshape(paths.shape[0], -1)

    def _squared_distances(self, paths: np.ndarray) -> np.ndarray:
        """Squared feature distances ``(n, N)`` from paths ``(n, l, d)`` to the library."""
        features = self.loadings(paths)
        # Squared distances by expansion: |a|^2 - 2 a.b + |b|^2, clipped at 0 for rounding.
        train = self.training_features
        squared = (
            (features**2).sum(axis=1)[:, None]
            - 2.0 * features @ train.T
            + (train**2).sum(axis=1)[None, :]
        )
        return np.maximum(squared, 0.0, out=squared)

    def posteriors(self, paths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Posteriors ``(n, C)`` and nearest-neighbour distances ``(n,)`` of paths ``(n, l, d)``."""
        squared = self._squared_distances(paths)
        nearest = np.argpartition(squared, self.k - 1, axis=1)[:, : self.k]
        codes = self.training_codes[nearest]
        n_classes = len(self.classes)
        votes = np.stack([(codes == c).mean(axis=1) for c in range(n_classes)], axis=1)
        distance = np.sqrt(squared.min(axis=1))
        if self.log_likelihood is None:
            return votes, distance
        return compensated_posterior(votes, self.log_likelihood, self.log_prior), distance

    def class_distances(self, paths: np.ndarray) -> np.ndarray:
        """Distance ``(n, C)`` from each path to the nearest library member of each class.

        Divided by :attr:`typical_distance` it says how good a member of each class a path
        would be (1 = as close to the class as a typical library flight is to its nearest
        neighbour); the stream's per-behaviour novelty test.
        """
        squared = self._squared_distances(paths)
        return np.sqrt(
            np.stack(
                [
                    squared[:, self.training_codes == c].min(axis=1)
                    for c in range(len(self.classes))
                ],
                axis=1,
            )
        )
