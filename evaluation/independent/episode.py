"""One-handed episodes: preparation, stroke, holds and retraction around a drawn path.

A :class:`Stroke` is the part of a movement that *is* the mime (or the shape): a path of
one hand in the level body frame over ``seconds``. :func:`perform` puts it into a timeline
the way people do it:

1. **preparation** 0.4-1.2 s: the hand travels on a gentle arc (bulging by up to 15 % of
   the distance) from wherever it is to the stroke's first point, while the other hand
   goes to its relaxed position (the person's rest style);
2. **hold before** 0-0.6 s (at least 0.05 s before a take-off or a land, whose stroke
   would otherwise run on from the preparation);
3. **the stroke**;
4. **hold after** 0-1.0 s (none after a hover, whose stroke is itself a hold);
5. **retraction** 0.4-1.2 s back to the relaxed position.

Times returned: episode start (the hand leaves where it was), stroke start and end, and
episode end (the hand is back at rest).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .person import Person
from .timeline import RATE, Timeline

Path = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Stroke:
    """A one-handed path: ``path(s)`` ``(n, 3)`` in the level frame for ``s`` in [0, 1].

    ``detail`` holds the drawn parameters (scalars); ``points_body`` and ``axes_body`` hold
    its geometry (points and unit directions in the level frame), which the session writes
    into the ground truth in both the body and the camera frame.
    """

    label: str
    side: int
    seconds: float
    path: Path
    detail: Mapping[str, Any] = field(default_factory=dict)
    points_body: Mapping[str, np.ndarray] = field(default_factory=dict)
    axes_body: Mapping[str, np.ndarray] = field(default_factory=dict)
    hold_before: tuple[float, float] = (0.0, 0.6)
    hold_after: tuple[float, float] = (0.0, 1.0)

    def points(self, n: int = 96) -> np.ndarray:
        """The path at ``n`` evenly spaced moments, its end included."""
        return self.path(np.linspace(0.0, 1.0, n))


@dataclass(frozen=True)
class EpisodeTimes:
    episode_start: float
    start: float
    end: float
    episode_end: float
    timing: Mapping[str, float]


def _seconds(value: float) -> float:
    """Durations are whole samples of the timeline."""
    return max(1, round(value * RATE)) / RATE


def perform(
    timeline: Timeline, rng: np.random.Generator, person: Person, stroke: Stroke
) -> EpisodeTimes:
    """Append one episode of ``stroke`` to ``timeline`` (phases in the module docstring)."""
    side, other = stroke.side, 1 - stroke.side
    first = stroke.path(np.zeros(1))[0]
    prep = _seconds(rng.uniform(0.4, 1.2))
    hold_before = _seconds(rng.uniform(*stroke.hold_before)) if stroke.hold_before[1] > 0 else 0.0
    hold_after = _seconds(rng.uniform(*stroke.hold_after)) if stroke.hold_after[1] > 0 else 0.0
    retract = _seconds(rng.uniform(0.4, 1.2))
    targets = {side: first, other: person.rest[other]}
    episode_start, _ = timeline.move_hands(
        prep,
        bow=float(rng.uniform(0.0, 0.15)),
        rng=rng,
        nod=_back_to_zero(timeline.state.nod),
        targets=targets,
    )
    if hold_before:
        timeline.hold(hold_before)
    held = timeline.state.hands.copy()

    def both_hands(s: np.ndarray) -> np.ndarray:
        out = np.broadcast_to(held, (len(s), 2, 3)).copy()
        out[:, side] = stroke.path(s)
        return out

    start, end = timeline.add(_seconds(stroke.seconds), hands=both_hands)
    if hold_after:
        timeline.hold(hold_after)
    _, episode_end = timeline.move_hands(
        retract, bow=float(rng.uniform(0.0, 0.15)), rng=rng, targets={side: person.rest[side]}
    )
    timing = {
        "preparation_s": prep,
        "hold_before_s": hold_before,
        "stroke_s": end - start,
        "hold_after_s": hold_after,
        "retraction_s": retract,
    }
    return EpisodeTimes(episode_start, start, end, episode_end, timing)


def _back_to_zero(nod: float) -> Callable[[np.ndarray], np.ndarray] | None:
    """A head still bent (after a phone or a watch) comes up during the preparation."""
    if nod == 0.0:
        return None
    return lambda s: nod * (1.0 - np.clip(s, 0.0, 1.0))
