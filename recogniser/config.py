"""Every tunable of the recogniser and its stream, validated once, with the reason for each
default (numbers and the commands behind them: ``docs/method-choices.md``).

A :class:`RecogniserConfig` is checked when it is made: a value that would crash the stream
later (``votes = 0``), or silently break it (thresholds out of order, a negative dwell, a
NaN), is a ``ValueError`` naming the field. The service reads it as the ``[recogniser]``
section of its settings (:mod:`service.settings`), so a bad value stops the service at start,
not at the first frame.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field

from .joints import HANDS
from .normalise import HUMAN_SCALE_FLOOR, ROBOT_SCALE_FLOOR


@dataclass(frozen=True)
class RecogniserConfig:
    """The recogniser's settings.

    Features and classifier (the thesis's method)
        ``length`` samples per trajectory (l); ``n_modes`` temporal modes (m; m = 2 on 3D
        gives the seed's d = 6); ``n_neighbors`` (the seed's k = 9); ``compensate`` bias;
        ``centre`` the stacked PCA.
    Normalisation
        ``human_scale_floor`` / ``robot_scale_floor`` in metres; ``origin`` ``"start"`` or
        ``"mean"``; ``level_planar``: a window is also read levelled, its path turned so
        that the plane it moves in is level and cut to its newest ``planar_turns`` turns, for
        the behaviours whose flights are planar figures (a circle is a circle in any plane
        and for any number of turns; the library's circles are level and about one turn);
        ``newest_stroke``: a to-and-fro window is also read as its newest stroke, for the
        behaviours whose flights are strokes (beckoning pulls again and again; the library's
        summons are one approach). Which behaviours are planar or strokes is learnt from
        their flights (:mod:`recogniser.flight_shape`).
    Body part (:mod:`recogniser.body_frame`; heights in arm lengths from the shoulder)
        ``candidates`` the joints that may mime; a hand is *active* in a window when it is
        tracked and at ``active_elevation`` or higher in ``active_fraction`` of its frames
        (a hanging arm is at about -0.95, a hand on the hip -0.6, the real circles' lowest
        5 % -0.6); with ``one_hand`` a window in which the other hand is at
        ``other_elevation`` or higher (about the torso) in ``other_raised_fraction`` of its
        frames is no gesture: mimes are one-handed.
    Windows
        ``windows`` the lengths (s) of the windows that end at every hop, classified each
        (strokes last 0.6-3 s: a short window sees a short stroke whole, a long one most of a
        long stroke); ``hop`` seconds between hops; ``min_coverage`` fraction of a window
        that must be tracked; ``max_gap`` seconds of tracking gap that resampling may bridge,
        and beyond which the stream forgets everything before the gap.
    Rejection (:mod:`recogniser.rejection`)
        ``max_speed`` hand speed (m/s, over 0.1 s) that no mime reaches: 1.2 times the
        fastest real mime of the tuning subjects (MSR Action3D a09_s02_e01, 5.10 m/s,
        ``python -m evaluation.real_mimes``); ``rejection_threshold``: a window counts
        only if the learnt probability that it is a mime of its leading behaviour is at least
        this; None (the default) takes the threshold chosen with the fitted rejection on the
        operating curve of the tuning data (:attr:`recogniser.rejection.MimeRejection.
        threshold`).
    Decision (:mod:`recogniser.voting`: the one confidence and dwell mechanism; the service
    adds none of its own)
        ``votes`` recent hops combined with Hanning weights; ``enter_threshold`` weighted
        vote to become current and ``exit_threshold`` to stop being it (hysteresis);
        ``dwell`` seconds a new leader must lead first; ``still_dwell`` the same for the
        behaviours whose flights are still (hover: a person holds still until the drone
        reacts, so a 0.8 s hold must do: the shortest window, 0.6 s, and three votes);
        ``behaviour_dwell`` per-behaviour overrides of both; ``hold_after_stroke`` seconds
        more that a still behaviour (hover) must lead right after another behaviour was
        decided, before the hand has left the gesture space (people hold the end of a
        stroke; :mod:`recogniser.streaming`).
    """

    length: int = 32
    n_modes: int = 2
    n_neighbors: int = 9
    compensate: bool = True
    centre: bool = True
    human_scale_floor: float = HUMAN_SCALE_FLOOR
    robot_scale_floor: float = ROBOT_SCALE_FLOOR
    origin: str = "start"
    level_planar: bool = True
    planar_turns: float = 1.0
    newest_stroke: bool = True
    candidates: tuple[str, ...] = HANDS
    active_elevation: float = -0.6
    active_fraction: float = 0.8
    one_hand: bool = True
    other_elevation: float = -0.35
    other_raised_fraction: float = 0.2
    windows: tuple[float, ...] = (0.6, 1.0, 1.5, 2.2)
    hop: float = 0.1
    min_coverage: float = 0.8
    max_gap: float = 0.5
    max_speed: float = 6.1
    rejection_threshold: float | None = None
    votes: int = 5
    enter_threshold: float = 0.6
    exit_threshold: float = 0.4
    dwell: float = 0.3
    still_dwell: float = 0.0
    behaviour_dwell: tuple[tuple[str, float], ...] = ()
    hold_after_stroke: float = 1.5
    extra: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        # Lists from a settings file or JSON become the tuples the dataclass is frozen with.
        object.__setattr__(self, "candidates", tuple(self.candidates))
        object.__setattr__(self, "windows", tuple(float(w) for w in self.windows))
        pairs = self.behaviour_dwell
        if isinstance(pairs, Mapping):
            pairs = tuple(pairs.items())
        object.__setattr__(self, "behaviour_dwell", tuple((str(b), float(s)) for b, s in pairs))
        _check(self)

    @property
    def window(self) -> float:
        """The longest window (s): how much of the past the stream keeps."""
        return max(self.windows)

    def as_dict(self) -> dict:
        return asdict(self)


def _check(c: RecogniserConfig) -> None:
    def need(ok: bool, name: str, rule: str) -> None:
        if not ok:
            raise ValueError(f"RecogniserConfig.{name} {rule}, got {getattr(c, name)!r}")

    def finite(name: str) -> float:
        value = getattr(c, name)
        need(isinstance(value, int | float) and math.isfinite(value), name, "must be a number")
        return float(value)

    for name in ("length", "n_modes", "n_neighbors", "votes"):
        value = getattr(c, name)
        low = 2 if name == "length" else 1
        need(isinstance(value, int) and value >= low, name, f"must be an integer >= {low}")
    for name in ("human_scale_floor", "robot_scale_floor", "hop", "max_speed", "planar_turns"):
        need(finite(name) > 0, name, "must be a positive number")
    for name in ("min_coverage", "active_fraction", "other_raised_fraction"):
        need(0 < finite(name) <= 1, name, "must be in (0, 1]")
    names = ["enter_threshold", "exit_threshold"]
    if c.rejection_threshold is not None:
        names.append("rejection_threshold")
    for name in names:
        need(0 <= finite(name) <= 1, name, "must be in [0, 1]")
    need(c.exit_threshold <= c.enter_threshold, "exit_threshold", "must not exceed enter_threshold")
    need(finite("max_gap") > 0, "max_gap", "must be a positive number")
    need(finite("dwell") >= 0, "dwell", "must be a number >= 0")
    need(finite("hold_after_stroke") >= 0, "hold_after_stroke", "must be a number >= 0")
    need(finite("still_dwell") >= 0, "still_dwell", "must be a number >= 0")
    for name in ("active_elevation", "other_elevation"):
        need(-1 <= finite(name) <= 1, name, "must be in [-1, 1] (arm lengths from the shoulder)")
    need(c.origin in ("start", "mean"), "origin", "must be 'start' or 'mean'")
    need(
        bool(c.candidates) and all(isinstance(j, str) for j in c.candidates),
        "candidates",
        "must name at least one joint",
    )
    need(
        bool(c.windows) and all(math.isfinite(w) and w > 0 for w in c.windows),
        "windows",
        "must be positive seconds",
    )
    need(
        all(math.isfinite(s) and s >= 0 for _, s in c.behaviour_dwell),
        "behaviour_dwell",
        "must be (behaviour, seconds >= 0) pairs",
    )
