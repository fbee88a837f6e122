"""A person tracing a drone's flight path with one hand.

Mapping a flight into the body
------------------------------
A flight is a track of the pseudo-joint ``vehicle`` in the canonical frame with the user
at the origin and ``y`` up. The direction *out* from the user to the vehicle (its first
tracked position, horizontally; if that is within 0.5 m of the user, ``-z``, the way a
viewer at the origin looks) becomes the person's *forward*; up stays up; their *left* is
``up x forward``. So a flight coming towards the user becomes the hand coming towards the
body, a climb a rise, and a circle stays a circle of the same turn.

Size, place and time
--------------------
* The path is scaled so its largest extent along the body's axes is 0.2-0.4 m (times
  reach ``k``); a flight whose extent is under 1 m (a hover that drifts) is scaled as if
  it were 1 m, so its small drift stays small instead of becoming an arm-sized motion.
* Its bounding box is centred at lateral ``sign * [0.05, 0.20]``, up ``[0.00, 0.20]``,
  forward ``[0.30, 0.42]`` (retried 1 % smaller while the hand cannot reach it).
* It is drawn in 1.0-2.5 s. Time follows the flight's own clock (a hover stays still, a
  climb keeps its speed profile) through a person's uneven pace,
  ``w(s) = s + a sin(pi s) / pi + b sin(2 pi s) / (2 pi)`` with ``|a| + |b| <= 0.25``
  (monotone: the speed never drops below 75 % or rises above 125 % of the even pace).

Preparation, holds and retraction are as for any mime (:mod:`.episode`).
"""

from __future__ import annotations

import numpy as np

from recogniser.joints import VEHICLE
from recogniser.track import JointTrack

from .episode import Stroke
from .mimes import fitted
from .person import Person, side_sign

EXTENT_FLOOR = 1.0
"""Metres of flight below which a path is not enlarged further (see the module docstring)."""


def flight_axes(positions: np.ndarray) -> np.ndarray:
    """Rows ``left, up, forward`` of the body, in the flight's frame (see the docstring)."""
    out = np.array([positions[0, 0], 0.0, positions[0, 2]])
    forward = (
        out / np.linalg.norm(out) if np.linalg.norm(out) >= 0.5 else np.array([0.0, 0.0, -1.0])
    )
    up = np.array([0.0, 1.0, 0.0])
    return np.stack([np.cross(up, forward), up, forward])


def flight_positions(flight: JointTrack) -> tuple[np.ndarray, np.ndarray]:
    """Times and positions of the tracked frames of a flight."""
    if not flight.has_joint(VEHICLE):
        raise ValueError(f"a flight is a track of the joint {VEHICLE!r}; got {flight.joint_names}")
    positions = flight.joint(VEHICLE)
    tracked = ~np.isnan(positions[:, 0])
    if tracked.sum() < 2:
        raise ValueError(
            f"flight {flight.source or flight.label!r} has fewer than two tracked frames"
        )
    return flight.times[tracked], positions[tracked]


def draw_trace(
    rng: np.random.Generator, person: Person, side: int, flight: JointTrack, behaviour: str
) -> Stroke:
    """The stroke of hand ``side`` tracing ``flight`` (see the module docstring)."""
    times, positions = flight_positions(flight)
    axes = flight_axes(positions)
    body = positions @ axes.T
    low, high = body.min(axis=0), body.max(axis=0)
    flight_extent = float(np.max(high - low))
    middle = (low + high) / 2
    clock = (times - times[0]) / (times[-1] - times[0])
    target = rng.uniform(0.2, 0.4) * person.scale
    anchor = (
        np.array(
            [
                side_sign(side) * rng.uniform(0.05, 0.20),
                rng.uniform(0.0, 0.20),
                rng.uniform(0.30, 0.42),
            ]
        )
        * person.scale
    )
    a = rng.uniform(-0.25, 0.25)
    b = rng.uniform(-1.0, 1.0) * (0.25 - abs(a))
    seconds = float(rng.uniform(1.0, 2.5))

    def draw(shrink: float) -> Stroke:
        scale = target * shrink / max(flight_extent, EXTENT_FLOOR)

        def path(s: np.ndarray) -> np.ndarray:
            warped = s + a * np.sin(np.pi * s) / np.pi + b * np.sin(2 * np.pi * s) / (2 * np.pi)
            at = np.stack([np.interp(warped, clock, body[:, i]) for i in range(3)], -1)
            return anchor + scale * (at - middle)

        detail = {
            "scale": float(scale),
            "extent_m": float(scale * flight_extent),
            "flight_extent_m": flight_extent,
            "warp_a": float(a),
            "warp_b": float(b),
            "flight_label": flight.label,
            "flight_source": flight.source,
            "flight_to_body": tuple(tuple(float(v) for v in row) for row in axes),
        }
        return Stroke(behaviour, side, seconds, path, detail, {"anchor": anchor})

    return fitted(rng, person, side, draw)
