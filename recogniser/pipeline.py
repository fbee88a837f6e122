"""The offline recogniser: a behaviour library in, a fitted feature + classifier model out.

``prepare_flights`` and ``prepare_gesture`` turn tracks into the collection shape
``(n, 3, l)`` with the normalisation of :mod:`recogniser.normalise`; ``make_classifier`` is
the scikit-learn pipeline (feature extractor + back end) that the evaluation and the stream
share. Everything is configured by one :class:`RecogniserConfig` (:mod:`recogniser.config`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from sklearn.pipeline import Pipeline

from .classifier import BiasCompensatedKNN
from .config import RecogniserConfig
from .features import StackedPCA
from .flight_shape import LibraryShapes
from .joints import VEHICLE
from .normalise import normalise_path, rotate_about_vertical
from .resample import resample
from .track import JointTrack


def prepare_flight(track: JointTrack, config: RecogniserConfig) -> np.ndarray:
    """A flight (joint ``vehicle``) as a normalised path ``(l, 3)``."""
    path = resample(track.times, track.joint(VEHICLE), config.length)
    return normalise_path(path, config.robot_scale_floor, config.origin)


def prepare_flights(tracks: Sequence[JointTrack], config: RecogniserConfig) -> np.ndarray:
    """Flights as a collection ``(n, 3, l)``."""
    return np.stack([prepare_flight(t, config).T for t in tracks])


def prepare_hand_path(
    times: np.ndarray,
    path: np.ndarray,
    yaw: float,
    config: RecogniserConfig,
    start: float | None = None,
    end: float | None = None,
) -> np.ndarray:
    """A body-relative hand path ``(T, 3)`` as a normalised path ``(l, 3)``."""
    aligned = rotate_about_vertical(path, yaw)
    resampled = resample(times, aligned, config.length, start, end, max_gap=config.max_gap)
    return normalise_path(resampled, config.human_scale_floor, config.origin)


def prepare_gesture(track: JointTrack, config: RecogniserConfig) -> np.ndarray:
    """A whole recorded gesture as a normalised path ``(l, 3)`` of its most informative part.

    Offline use (a recorded, segmented gesture): the gesture-space gate is not applied, so
    any candidate may win; the stream applies it per window.
    """
    from .isolation import isolate_body_part

    part = isolate_body_part(
        track.positions,
        track.joint_names,
        config.candidates,
        active_elevation=-1.0,
        min_active_fraction=0.0,
    )
    if part is None:
        raise ValueError(
            f"{track.source or 'track'}: none of the candidate joints "
            f"{', '.join(config.candidates)} is in the track"
        )
    # The part's path is already in the body frame: no yaw left to undo.
    return prepare_hand_path(track.times, part.path, 0.0, config)


def make_classifier(config: RecogniserConfig) -> Pipeline:
    """Proposed-stacking PCA + bias-compensated KNN, as one scikit-learn pipeline; its first
    step records each behaviour's flight shape (:mod:`recogniser.flight_shape`), which the
    stream's front end reads."""
    return Pipeline(
        [
            ("shapes", LibraryShapes()),
            ("features", StackedPCA(n_modes=config.n_modes, centre=config.centre)),
            (
                "knn",
                BiasCompensatedKNN(n_neighbors=config.n_neighbors, compensate=config.compensate),
            ),
        ]
    )


def fit_library(
    library: Sequence[JointTrack], config: RecogniserConfig | None = None
) -> tuple[Pipeline, RecogniserConfig]:
    """Fit the classifier on a behaviour library (flights labelled with behaviours)."""
    config = config or RecogniserConfig()
    unlabelled = [t.source or str(i) for i, t in enumerate(library) if t.label is None]
    if unlabelled:
        raise ValueError(f"behaviour library has unlabelled flights: {unlabelled[:5]}")
    labels = np.array([t.label for t in library])
    if len(np.unique(labels)) < 2:
        raise ValueError("a behaviour library needs at least two behaviours")
    model = make_classifier(config).fit(prepare_flights(library, config), labels)
    return model, config
