"""What kind of motion a behaviour's flights are: still, a stroke, or a planar figure.

The front end reads a window's path in more than one way (:mod:`recogniser.observe`): as it
is, levelled into the plane it moves in, or cut to its newest stroke. Which readings may lead
to which behaviour is a property of the behaviour's *flights*, not a list of names, so a
behaviour added to the library gets the readings its flights call for:

* **planar** (a figure drawn in a plane: a circle, a square, a figure of eight): the flight
  spans two directions (scatter eigenvalues ``l2 / l3 >= PLANAR_SPREAD``) and hardly a third
  (``l1 / l2 <= FLAT``). A person may draw such a figure in any plane and any number of
  times, so a window's levelled path may lead to it.
* **stroke** (one motion along a direction: take-off, land, summon): one direction
  dominates (``l2 / l3 < PLANAR_SPREAD``) and the flight ends far from where it started
  (net displacement ``>= STROKE_NET`` of its extent). A person may repeat a stroke to and fro
  (beckoning, pumping a hand up), so the newest stroke of a to-and-fro window may lead to it.
* **still** (hover): the flight's extent is below the robot's scale floor, i.e. its
  normalised extent is under 1 (:mod:`recogniser.normalise`).
* **other**: none of these (a 3D wander, a spiral climb...): read as it is only.

A behaviour's shape is the most common shape of its flights (:class:`LibraryShapes`).

Whether a stroke may be **repeated** is learnt from the library's variety too
(:func:`repeatable_behaviours`): a behaviour is repeatable if its flights flown backwards are
still nearest to flights of the same behaviour. A summon flown backwards goes away
horizontally, which the library's summons from every direction also do, so a beckoning
hand's return stroke is no other behaviour; a take-off flown backwards is a land, so a hand
pumped up and down is not read as take-offs (its newest stroke would be either). The
synthetic library (``python -m recogniser.flight_shape`` prints it): circle planar in 100 of
100 flights, take-off, land and summon strokes, hover still.
"""

from __future__ import annotations

from collections import Counter
from enum import StrEnum

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils.validation import check_is_fitted

PLANAR_SPREAD = 0.3
"""Second over first scatter eigenvalue from which a path spans a plane (an ellipse of
aspect 0.55 or rounder)."""
FLAT = 0.15
"""Third over second eigenvalue up to which a planar path is flat."""
STROKE_NET = 0.6
"""Net displacement over extent from which a one-directional path is a stroke."""


class FlightShape(StrEnum):
    """The kind of motion of a path or of a behaviour's flights (module docstring)."""

    STILL = "still"
    STROKE = "stroke"
    PLANAR = "planar"
    OTHER = "other"


def spread(path: np.ndarray) -> np.ndarray:
    """Scatter eigenvalues of a path ``(n, 3)``, ascending."""
    centred = np.asarray(path, float) - np.mean(path, axis=0)
    return np.linalg.eigvalsh(centred.T @ centred)


def shape_of(path: np.ndarray, scale_floor: float = 1.0) -> FlightShape:
    """The shape of one path ``(n, 3)`` whose extent below ``scale_floor`` is still.

    Examples
    --------
    >>> s = np.linspace(0, 2 * np.pi, 40)
    >>> shape_of(np.column_stack([np.cos(s), 0 * s, np.sin(s)]))
    <FlightShape.PLANAR: 'planar'>
    >>> shape_of(np.column_stack([0 * s, s, 0.05 * np.sin(3 * s)]))
    <FlightShape.STROKE: 'stroke'>
    >>> shape_of(0.01 * np.column_stack([np.cos(s), np.sin(s), s]))
    <FlightShape.STILL: 'still'>
    """
    points = np.asarray(path, float)
    extent = float(np.ptp(points, axis=0).max())
    if extent < scale_floor * (1 - 1e-6):  # a normalised flight at the floor has extent 1
        return FlightShape.STILL
    low, middle, high = np.maximum(spread(points), 0.0)
    if high <= 0:
        return FlightShape.STILL
    if middle / high >= PLANAR_SPREAD:
        return FlightShape.PLANAR if low <= FLAT * middle else FlightShape.OTHER
    net = float(np.linalg.norm(points[-1] - points[0]))
    return FlightShape.STROKE if net >= STROKE_NET * extent else FlightShape.OTHER


def repeatable_behaviours(paths: np.ndarray, labels) -> frozenset[str]:
    """The behaviours whose normalised flights ``(n, 3, l)`` (start at the origin), flown
    backwards, have a flight of the same behaviour as their nearest (Euclidean) neighbour
    more often than not (module docstring)."""
    paths = np.asarray(paths, float)
    labels = np.asarray([str(label) for label in labels])
    flat = paths.reshape(len(paths), -1)
    backwards = (paths[:, :, ::-1] - paths[:, :, -1:]).reshape(len(paths), -1)
    squared = (backwards**2).sum(1)[:, None] - 2.0 * backwards @ flat.T + (flat**2).sum(1)[None, :]
    nearest = labels[np.argmin(squared, axis=1)]
    return frozenset(str(b) for b in np.unique(labels) if np.mean(nearest[labels == b] == b) > 0.5)


class LibraryShapes(TransformerMixin, BaseEstimator):
    """Learn each behaviour's :class:`FlightShape` from its normalised flights; pass them on.

    A pipeline step before the features (:func:`recogniser.pipeline.make_classifier`): it
    transforms nothing, it only records, per class, the most common shape of its flights
    (normalised paths, so the scale floor is an extent of 1).

    Attributes
    ----------
    shapes_ : dict of str to FlightShape
    repeatable_ : frozenset of str
        The behaviours a person may repeat to and fro (:func:`repeatable_behaviours`).
    """

    def fit(self, X, y=None):
        X = np.asarray(X, dtype=float)
        labels = np.asarray(y if y is not None else np.zeros(len(X)))
        self.shapes_: dict[str, FlightShape] = {}
        for label in np.unique(labels):
            counts = Counter(shape_of(x.T) for x in X[labels == label])
            self.shapes_[str(label)] = counts.most_common(1)[0][0]
        self.repeatable_ = repeatable_behaviours(X, labels)
        self.n_features_in_ = int(np.prod(X.shape[1:])) if X.ndim > 1 else 1
        return self

    def transform(self, X):
        check_is_fitted(self, "shapes_")
        return X


def main() -> int:  # pragma: no cover - a report
    from .config import RecogniserConfig
    from .pipeline import prepare_flights
    from .synthetic_flights import synthetic_behaviours

    library = synthetic_behaviours()
    paths = prepare_flights(library, RecogniserConfig())
    for behaviour in sorted({t.label for t in library if t.label}):
        counts = Counter(
            shape_of(p.T) for p, t in zip(paths, library, strict=True) if t.label == behaviour
        )
        print(behaviour, dict(counts))
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
