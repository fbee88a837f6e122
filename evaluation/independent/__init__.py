"""A second, independent generator of synthetic people miming to a drone, for testing.

It shares none of the choices of :mod:`evaluation.people`: its own body model, strokes,
timing, camera, tracker noise and everyday motion (``docs/evaluation-independent.md``).
Use it only to test the recogniser, never to fit or choose anything.

Every session is seeded: the same seed gives the same session, byte for byte. Coordinates
are the canonical frame (:mod:`recogniser.joints`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from recogniser.track import JointTrack

from .compose import Session, build_everyday, build_mimes, build_shapes, build_traces
from .mimes import BEHAVIOURS


def mime_session(seed: int, behaviours: Sequence[str] = BEHAVIOURS) -> Session:
    """About 45 s (40-50) in which a person mimes each of ``behaviours`` once, in a random
    order, with everyday motion between some of them."""
    return build_mimes(seed, behaviours).session


def everyday_session(seed: int, seconds: float = 60.0) -> Session:
    """``seconds`` of everyday motion and no mime."""
    return build_everyday(seed, seconds).session


def shapes_session(seed: int) -> Session:
    """6-9 non-circle shapes drawn in the air at mime size and speed, between everyday
    motion; no mime. Each shape is a non-mime span labelled with its name."""
    return build_shapes(seed).session


def traced_session(
    seed: int,
    flights: Sequence[JointTrack],
    behaviour_of: Callable[[JointTrack], str] | None = None,
) -> Session:
    """A person traces each flight path with one hand (each a mime of the flight's label,
    or of ``behaviour_of(flight)``), between everyday motion."""
    return build_traces(seed, flights, behaviour_of).session


__all__ = ["Session", "everyday_session", "mime_session", "shapes_session", "traced_session"]
