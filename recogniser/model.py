"""The fitted recogniser as arrays, for the per-frame stream.

A scikit-learn ``predict_proba`` call on one sample costs about 1 ms, nearly all of it call
overhead (measured here, see the notes); the same projection and brute-force k-NN in numpy
costs microseconds. :class:`BehaviourModel` copies the fitted arrays out of the pipeline of
:func:`recogniser.pipeline.make_classifier` and evaluates the same model with the same
kernel (:mod:`recogniser.kernel`): a test pins that its posteriors equal the estimator's.

:meth:`BehaviourModel.score` computes the distances to the library once per batch and gives
both what the classifier needs (posteriors) and what the stream's novelty test needs (the
distance to the nearest flight of each behaviour).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from sklearn.pipeline import Pipeline

from . import kernel
from .classifier import BiasCompensatedKNN, compensated_posterior
from .features import StackedPCA
from .flight_shape import FlightShape
from .rejection import MimeRejection


@dataclass(frozen=True)
class Scores:
    """Per path: ``posterior (n, C)`` over the classes and ``nearest (n, C)``, the distance
    to the nearest library member of each class (in feature units)."""

    posterior: np.ndarray
    nearest: np.ndarray


@dataclass(frozen=True)
class BehaviourModel:
    """Stacked-PCA projection + (bias-compensated) k-NN of a behaviour library, as arrays.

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
    shapes : tuple of FlightShape
        Per class, the shape of its flights (:mod:`recogniser.flight_shape`): which readings
        of a window may lead to it.
    repeatable : frozenset of str
        The behaviours a person may repeat to and fro (beckoning), learnt from the flights
        (:func:`recogniser.flight_shape.repeatable_behaviours`).
    rejection : MimeRejection or None
        The learnt rejection of non-mimes fitted for this library (:mod:`recogniser.
        rejection`), which the stream applies by default; None: every classified window is
        kept (as when recording the windows a rejection is fitted on).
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
    shapes: tuple[FlightShape, ...] = ()
    repeatable: frozenset[str] = frozenset()
    rejection: MimeRejection | None = None

    @classmethod
    def from_pipeline(cls, pipeline: Pipeline) -> BehaviourModel:
        features: StackedPCA = pipeline.named_steps["features"]
        knn: BiasCompensatedKNN = pipeline.named_steps["knn"]
        classes = tuple(str(c) for c in knn.classes_)
        step = pipeline.named_steps.get("shapes")
        learnt = step.shapes_ if step is not None else {}
        return cls(
            classes=classes,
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
            shapes=tuple(learnt.get(c, FlightShape.OTHER) for c in classes),
            repeatable=step.repeatable_ if step is not None else frozenset(),
        )

    def with_rejection(self, rejection: MimeRejection | None) -> BehaviourModel:
        """The same model with ``rejection`` as its learnt rejection."""
        return replace(self, rejection=rejection)

    def shaped(self, shape: FlightShape) -> frozenset[int]:
        """The class indices whose flights have ``shape``."""
        return frozenset(k for k, s in enumerate(self.shapes) if s is shape)

    @property
    def length(self) -> int:
        return int(self.components.shape[1])

    def loadings(self, paths: np.ndarray) -> np.ndarray:
        """Features ``(n, m * d)`` of paths ``(n, l, d)``."""
        return kernel.loadings(self.components, np.swapaxes(paths, 1, 2), self.centre)

    def score(self, paths: np.ndarray) -> Scores:
        """Posteriors and per-class nearest distances of paths ``(n, l, d)``."""
        squared = kernel.squared_distances(self.loadings(paths), self.training_features)
        n_classes = len(self.classes)
        votes = kernel.votes(kernel.nearest(squared, self.k), self.training_codes, n_classes)
        if self.log_likelihood is not None:
            votes = compensated_posterior(votes, self.log_likelihood, self.log_prior)
        return Scores(votes, kernel.nearest_by_class(squared, self.training_codes, n_classes))

    def posteriors(self, paths: np.ndarray) -> np.ndarray:
        """Posteriors ``(n, C)`` of paths ``(n, l, d)`` (as the estimator's predict_proba)."""
        return self.score(paths).posterior
