"""The offline recogniser: a behaviour library in, a fitted feature + classifier model out.

``prepare_flights`` and ``prepare_gesture`` turn tracks into the collection shape
``(n, 3, l)`` with the normalisation of :mod:`recogniser.normalise`; ``make_classifier`` is
the scikit-learn pipeline (feature extractor + back end) that the evaluation and the stream
share. Everything is configured by one :class:`RecogniserConfig`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, field

import numpy as np
from sklearn.pipeline import Pipeline

from .classifier import BiasCompensatedKNN
from .features import StackedPCA
from .joints import HANDS, VEHICLE
from .normalise import (
    HUMAN_SCALE_FLOOR,
    ROBOT_SCALE_FLOOR,
    body_yaw,
    normalise_path,
    rotate_about_vertical,
)
from .resample import resample
from .track import JointTrack


@dataclass(frozen=True)
class RecogniserConfig:
    """Every tunable of the recogniser and the stream, with the reason for each default.

    Features and classifier
        ``length`` samples per trajectory (l); ``n_modes`` temporal modes (m; m = 2 on 3D
        gives the seed's d = 6); ``n_neighbors`` (the seed's k = 9); ``compensate`` bias;
        ``centre`` the stacked PCA.
    Normalisation
        ``human_scale_floor`` / ``robot_scale_floor`` in metres; ``origin``.
    Body part
        ``candidates`` joints; ``raise_height`` metres above the torso; ``min_raised_fraction``.
    Stream
        ``window`` seconds per classified window (strokes last 1-3 s; 1.5 s scored best on
        scripted sessions, see the issue notes); ``hop`` seconds
        between windows; ``votes`` recent windows combined with Hanning weights;
        ``enter_threshold`` weighted probability to switch to a behaviour and
        ``exit_threshold`` to leave it (hysteresis); ``dwell`` seconds a new candidate must
        persist before it is emitted; ``novelty_factor`` times the library's typical
        nearest-neighbour distance beyond which a window is "like no behaviour" (aimless):
        the window's nearest flight *of its leading behaviour* must be nearer than that;
        ``novelty_factors`` per-behaviour overrides (hover and summon, the behaviours
        everyday motion triggered most, 3; circle, whose 1.5 s windows see part of a turn,
        4.5); ``min_coverage`` fraction of the window that must be tracked; ``max_gap``
        seconds of tracking gap that resampling may bridge; ``behaviour_dwell``
        per-behaviour dwell overrides (hover: a hand held still 1 s, not a pause).
    Gesture space and plausibility (against false commands on everyday motion; numbers in
    ``docs/method-choices.md``)
        ``min_forward`` metres the hand must be in front of the torso and ``max_lateral``
        at most to either side of it (in ``min_raised_fraction`` of the window);
        ``one_hand``: mimes are one-handed, a window where the other hand is raised in
        ``other_raised_fraction`` of its frames is no gesture; ``max_speed`` m/s the hand may
        not exceed over ``speed_baseline`` s (mimes are slow, throws and swats are not).
    """

    length: int = 32
    n_modes: int = 2
    n_neighbors: int = 9
    compensate: bool = True
    centre: bool = True
    human_scale_floor: float = HUMAN_SCALE_FLOOR
    robot_scale_floor: float = ROBOT_SCALE_FLOOR
    origin: str = "start"
    candidates: tuple[str, ...] = HANDS
    raise_height: float = 0.05
    min_raised_fraction: float = 0.9
    window: float = 1.5
    hop: float = 0.1
    votes: int = 7
    enter_threshold: float = 0.6
    exit_threshold: float = 0.4
    dwell: float = 0.3
    novelty_factor: float = 4.0
    min_coverage: float = 0.8
    max_gap: float = 0.5
    min_forward: float = 0.05
    max_lateral: float = 0.5
    one_hand: bool = True
    other_raised_fraction: float = 0.2
    max_speed: float = 1.5
    speed_baseline: float = 0.2
    novelty_factors: tuple[tuple[str, float], ...] = (
        ("circle", 4.5),
        ("hover", 3.0),
        ("summon", 3.0),
    )
    behaviour_dwell: tuple[tuple[str, float], ...] = (("hover", 1.0),)
    extra: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        return asdict(self)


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
        raise_height=-np.inf,
        min_raised_fraction=0.0,
    )
    if part is None:
        raise ValueError(
            f"{track.source or 'track'}: none of the candidate joints "
            f"{', '.join(config.candidates)} is in the track"
        )
    yaw = track_yaw(track)
    return prepare_hand_path(track.times, part.path, yaw, config)


def track_yaw(track: JointTrack) -> float:
    if track.has_joint("shoulder_left") and track.has_joint("shoulder_right"):
        return body_yaw(track.joint("shoulder_left"), track.joint("shoulder_right"))
    return 0.0


def make_classifier(config: RecogniserConfig) -> Pipeline:
    """Proposed-stacking PCA + bias-compensated KNN, as one scikit-learn pipeline."""
    return Pipeline(
        [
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
