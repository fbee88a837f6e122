"""The one k-NN kernel: stacked-PCA loadings, squared distances, neighbour votes.

Both the scikit-learn estimators (:class:`recogniser.features.StackedPCA`,
:class:`recogniser.classifier.BiasCompensatedKNN`) and the stream's fitted arrays
(:class:`recogniser.model.BehaviourModel`) call these functions, so the estimator and the
stream compute the same numbers in the same way. They are plain numpy on whole batches: a
scikit-learn call on one sample costs ~1 ms of overhead, these cost microseconds.

* Loadings (seed eq 2.7): ``y = U_1:m^T x`` for each trajectory ``x (l x d)``, after
  removing each dimension's temporal mean when the basis was centred; flattened mode-major.
* Squared Euclidean distances by expansion ``|a|^2 - 2 a.b + |b|^2``, clipped at 0
  (rounding can make it slightly negative).
* Votes: the fraction of the ``k`` nearest training samples in each class.
"""

from __future__ import annotations

import numpy as np

_CHUNK = 1024  # rows of queries per distance block: bounds memory for big evaluations


def loadings(components: np.ndarray, collection: np.ndarray, centre: bool) -> np.ndarray:
    """Features ``(n, m * d)`` of a collection ``(n, d, l)`` on temporal modes ``(m, l)``."""
    if centre:
        collection = collection - collection.mean(axis=2, keepdims=True)
    # (m, l) @ (l, d) -> (m, d) per trajectory, flattened mode-major.
    return np.einsum("ml,ndl->nmd", components, collection).reshape(collection.shape[0], -1)


def squared_distances(features: np.ndarray, training: np.ndarray) -> np.ndarray:
    """Squared Euclidean distances ``(n, N)`` from features ``(n, f)`` to training ``(N, f)``."""
    squared = (
        (features**2).sum(axis=1)[:, None]
        - 2.0 * features @ training.T
        + (training**2).sum(axis=1)[None, :]
    )
    return np.maximum(squared, 0.0, out=squared)


def nearest(squared: np.ndarray, k: int) -> np.ndarray:
    """Indices ``(n, k)`` of the k smallest entries of each row (in no particular order)."""
    if k >= squared.shape[1]:
        return np.broadcast_to(np.arange(squared.shape[1]), (squared.shape[0], squared.shape[1]))
    return np.argpartition(squared, k - 1, axis=1)[:, :k]


def votes(neighbours: np.ndarray, codes: np.ndarray, n_classes: int) -> np.ndarray:
    """Fractions ``(n, C)`` of each row's neighbours in each class (``codes``: class index)."""
    labels = codes[neighbours]
    return (labels[..., None] == np.arange(n_classes)).mean(axis=1)


def nearest_by_class(squared: np.ndarray, codes: np.ndarray, n_classes: int) -> np.ndarray:
    """Distance ``(n, C)`` from each row to its nearest training sample of each class."""
    return np.sqrt(np.stack([squared[:, codes == c].min(axis=1) for c in range(n_classes)], axis=1))


def knn_votes(
    features: np.ndarray, training: np.ndarray, codes: np.ndarray, k: int, n_classes: int
) -> np.ndarray:
    """k-NN vote fractions ``(n, C)`` of features against a training set, in row blocks."""
    blocks = [
        votes(nearest(squared_distances(features[i : i + _CHUNK], training), k), codes, n_classes)
        for i in range(0, features.shape[0], _CHUNK)
    ]
    return np.concatenate(blocks) if blocks else np.zeros((0, n_classes))
