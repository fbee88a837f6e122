"""Mimes made from the robot's own flights: the positives every learnt gate is fitted on.

The seed learns pantomime from the robot's behaviours, not from people. The classifier
already does (:mod:`recogniser.pipeline`); this module does it for the learnt rejection and
its threshold too. A **flight-mime** is a library flight as a person would trace it with
one hand: nothing in it comes from a drawing of a human mime, so a behaviour added to the
library gets its positives from its flights alone, with no code per behaviour.

Model (one flight -> one stroke; every rule reads the flight's shape,
:mod:`recogniser.flight_shape`, never its label)
----------------------------------------------------------------------------------------
1. **Part**: the whole flight, or (35 %) a part covering 65-100 % of it (a person stops
   early, or starts late).
2. **Seen from the person**: turned about the vertical so that where the drone is (the
   flight's mean bearing from the user) is in front of the person, within 45 degrees either
   side. The flight's "towards the user" becomes the hand's "towards the body"; up stays up.
3. **Plane**: a *planar* flight (a figure) is turned into a drawn plane: flat (35 %),
   facing the camera (35 %), sideways (10 %) or any orientation (20 %), each within 15
   degrees, spun about its normal at random (a figure is the same figure in any plane). Any
   other flight keeps its directions, tipped by up to 15 degrees about a horizontal axis.
4. **Repeated** (40 %): a *stroke* flight of a behaviour the library says may be repeated
   (its flights flown backwards are still that behaviour: :func:`recogniser.flight_shape.
   repeatable_behaviours`; beckoning, not a take-off, whose backward stroke is a land) is
   drawn to and fro, 3 or 5 strokes ending on a forward one; a closed *planar* figure (it
   ends within 0.35 of its extent of its start) is drawn 1.3-2.2 times round.
5. **Size**: the flight drawn at arm size, whatever its size in the world: its largest
   extent uniform in 0.08-0.95 m (scaled by height / 1.75 m), from a 10 cm circle drawn
   with the wrist to a circle of the whole arm (the real MSR Action3D tuning circles span
   1.0-1.5 arm lengths, 0.6-0.9 m; with log-uniform sizes, median 0.27 m, 90 % of the
   positives were smaller and slower than they are). A *still* flight (below the robot's
   1 m scale floor: the drone's drift in the wind, not a motion it means) is held, not
   traced: its path at the ratio of the two scale floors (0.15 m of hand for the robot's
   1 m, so it stays as still to the classifier as the flight is), times 0.1-1 (people hold
   more or less steadily).
6. **Timing**: the flight's own timing (its idle margins and speed profile) squeezed into a
   stroke of 0.5-3.0 s (repeated strokes 0.3-0.9 s each, figure turns 0.6-2.0 s each), on a
   monotone time warp ``u ** p``, ``p`` in 0.7-1.4.
7. **Place**: where people mime is a person's habit that no flight shows, so the figure's
   centre is drawn uniformly over the space a raised hand reaches in front of the miming
   shoulder, in arm lengths ``A``: 0.55 below to 0.8 above the shoulder, 0.15-0.9 forward,
   0.4 inwards to 0.7 outwards (the learnt rejection then learns where mimes are *not* from
   everyday motion alone);
   a figure that leaves the sphere of 0.95 ``A`` about the shoulder is moved towards the
   shoulder until it fits, and what still sticks out is pulled in (the arm stops there).
8. **Hand**: tremor of 1-4 mm at 5-11 Hz on top.

The person, their body, everyday motion between mimes and the tracker are the people
generator's (:mod:`evaluation.people`, :mod:`evaluation.body`, :mod:`evaluation.everyday`,
:mod:`evaluation.tracking`): they are the body and camera a mime is seen through, not a
mime. Either hand mimes (half the people), episodes are :meth:`evaluation.people.Timeline.
perform`'s (preparation, holds, retraction; no holds around a *still* flight, whose stroke
is itself a hold).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace

import numpy as np

from recogniser.flight_shape import FlightShape, repeatable_behaviours, shape_of
from recogniser.joints import VEHICLE
from recogniser.normalise import HUMAN_SCALE_FLOOR, ROBOT_SCALE_FLOOR
from recogniser.track import JointTrack

from . import everyday
from .body import SIDES, Body
from .motion import DT, samples, tremor, unit
from .people import Person, Session, Timeline, observe_session, walk_aside, walk_up
from .strokes import Stroke
from .tracking import TrackerModel

_FLIGHT_KIND = 3
PARTIAL = 0.35
BEARING_SPREAD = np.radians(45.0)
PLANES = {"flat": 0.35, "frontal": 0.35, "sideways": 0.10, "any": 0.20}
TILT = np.radians(15.0)
REPEATED = 0.4
ARM_SIZE = (0.08, 0.95)
"""The drawn figure's largest extent, metres for a person 1.75 m tall (uniform)."""
STILL_SCALE = HUMAN_SCALE_FLOOR / ROBOT_SCALE_FLOOR
STEADINESS = (0.1, 1.0)
STROKE_SECONDS = (0.5, 3.0)
REPEAT_SECONDS = (0.3, 0.9)
TURN_SECONDS = (0.6, 2.0)
CLOSED = 0.35
"""A planar figure is closed if it ends within this share of its extent of its start."""
ELEVATION = (-0.55, 0.8)
REACH = (0.15, 0.9)
OUTWARD = (-0.4, 0.7)


def flight_shapes(library: Sequence[JointTrack]) -> dict[int, FlightShape]:
    """Each flight's shape, by ``id`` of the track (raw flights: the robot's 1 m floor)."""
    return {id(f): shape_of(f.joint(VEHICLE), ROBOT_SCALE_FLOOR) for f in library}


def flight_stroke(
    flight: JointTrack,
    shape: FlightShape,
    body: Body,
    side: str,
    rng: np.random.Generator,
    may_repeat: bool = True,
) -> Stroke:
    """One library flight traced by ``side``'s hand (module docstring), in the body frame."""
    if flight.label is None:
        raise ValueError(f"{flight.source or 'flight'}: a flight-mime needs a labelled flight")
    times, path = _part(flight.times, flight.joint(VEHICLE), rng)
    path = _seen_from_person(path, rng)
    plane = "as flown"
    if shape is FlightShape.PLANAR:
        plane, path = _into_plane(path, rng)
    else:
        path = _tipped(path, rng)
    size, path = _sized(path, shape, body, rng)
    repeats, path, seconds = _timed(times, path, shape, rng, may_repeat)
    path = place_in_front(path, body, side, rng)
    path = path + tremor(len(path), rng.uniform(0.001, 0.004), rng)
    detail = {
        "flight": flight.subject or flight.source or "",
        "shape": str(shape),
        "plane": plane,
        "size": size,
        "seconds": seconds,
        "repeats": repeats,
    }
    return Stroke(str(flight.label), path, detail)


def flight_session(
    seed: int,
    library: Sequence[JointTrack],
    *,
    n_mimes: int | None = None,
    tracker: TrackerModel | None = None,
    everyday_motion: bool = True,
    shapes: Mapping[int, FlightShape] | None = None,
) -> Session:
    """A person tracing library flights (one of each behaviour, in a drawn order, each a
    flight drawn at random) with everyday motion between, as :func:`evaluation.people.
    mime_session` arranges mimes.

    Parameters
    ----------
    seed : int
        Seeds everything (sessions of another kind with the same seed differ).
    library : sequence of JointTrack
        Labelled flights (joint ``vehicle``).
    n_mimes : int, optional
        Mimes to perform (default one per behaviour); behaviours cycle in the drawn order.
    tracker : TrackerModel, optional
        Replace the drawn tracker.
    everyday_motion : bool
        Walk up, and act between mimes, half the time each.
    shapes : mapping, optional
        :func:`flight_shapes` of ``library``, if already computed.
    """
    rng = np.random.default_rng([int(seed), _FLIGHT_KIND])
    shapes = shapes if shapes is not None else flight_shapes(library)
    again = repeatable(library)
    by_behaviour: dict[str, list[JointTrack]] = {}
    for flight in library:
        by_behaviour.setdefault(str(flight.label), []).append(flight)
    person = Person.draw(rng)
    person = replace(person, side="left" if rng.random() < 0.5 else "right")
    drawn_tracker = TrackerModel.draw(rng)
    timeline = Timeline(person, rng)
    order = [str(b) for b in rng.permutation(sorted(by_behaviour))]
    if everyday_motion and rng.random() < 0.5:
        walk_up(timeline)
    else:
        timeline.rest(rng.uniform(1.5, 2.5))
    for k in range(len(order) if n_mimes is None else n_mimes):
        if everyday_motion and rng.random() < 0.15:
            walk_aside(timeline)
        if everyday_motion and rng.random() < 0.5:
            timeline.act(everyday.choose_act(rng))
        timeline.rest(rng.uniform(0.3, 3.0))
        flights = by_behaviour[order[k % len(order)]]
        flight = flights[int(rng.integers(len(flights)))]
        shape = shapes[id(flight)] if id(flight) in shapes else flight_shapes([flight])[id(flight)]
        may_repeat = str(flight.label) in again
        stroke = flight_stroke(flight, shape, person.body, person.side, rng, may_repeat)
        timeline.perform(stroke, holds=shape is not FlightShape.STILL)
    timeline.rest(rng.uniform(1.5, 3.0))
    return observe_session(timeline, tracker or drawn_tracker, int(seed), source="flights")


def _part(
    times: np.ndarray, path: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    if rng.random() >= PARTIAL or len(times) < 8:
        return times, path
    cover = rng.uniform(0.65, 1.0)
    first = rng.uniform(0.0, 1.0 - cover)
    n = len(times)
    keep = slice(int(first * n), max(int((first + cover) * n), int(first * n) + 4))
    return times[keep], path[keep]


def _yaw(angle: float) -> np.ndarray:
    """Rotation about +y taking +z towards +x by ``angle``."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _seen_from_person(path: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """The flight turned so the drone's mean bearing is in front of the person (+z)."""
    mean = path.mean(axis=0)
    if np.hypot(mean[0], mean[2]) > 0.5:
        bearing = float(np.arctan2(mean[0], mean[2]))
    else:  # over the user's head: any bearing
        bearing = float(rng.uniform(-np.pi, np.pi))
    turn = -bearing + rng.uniform(-BEARING_SPREAD, BEARING_SPREAD)
    return path @ _yaw(turn).T


def _rotation_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The smallest rotation taking unit vector ``a`` onto unit vector ``b`` (Rodrigues)."""
    axis = np.cross(a, b)
    sine, cosine = float(np.linalg.norm(axis)), float(a @ b)
    if sine < 1e-9:
        if cosine > 0:
            return np.eye(3)
        other = unit(np.cross(a, [1.0, 0.0, 0.0] if abs(a[0]) < 0.9 else [0.0, 1.0, 0.0]))
        return 2.0 * np.outer(other, other) - np.eye(3)  # half a turn about a perpendicular
    k = axis / sine
    cross = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + sine * cross + (1.0 - cosine) * cross @ cross


def rotation_about(axis: np.ndarray, angle: float) -> np.ndarray:
    """The rotation by ``angle`` (radians) about ``axis`` (Rodrigues)."""
    k = unit(axis)
    cross = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + np.sin(angle) * cross + (1.0 - np.cos(angle)) * cross @ cross


def random_unit(rng: np.random.Generator) -> np.ndarray:
    """A direction drawn uniformly on the sphere."""
    return unit(rng.normal(size=3))


def _near(direction: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A unit vector within :data:`TILT` of ``direction``."""
    tilt_axis = unit(np.cross(direction, random_unit(rng)))
    return rotation_about(tilt_axis, rng.uniform(0.0, TILT)) @ unit(direction)


def _into_plane(path: np.ndarray, rng: np.random.Generator) -> tuple[str, np.ndarray]:
    names = list(PLANES)
    plane = str(rng.choice(names, p=[PLANES[n] for n in names]))
    target = {
        "flat": np.array([0.0, 1.0, 0.0]),
        "frontal": np.array([0.0, 0.0, 1.0]),
        "sideways": np.array([1.0, 0.0, 0.0]),
    }.get(plane)
    normal = random_unit(rng) if target is None else _near(target, rng)
    centre = path.mean(axis=0)
    centred = path - centre
    own = np.linalg.eigh(centred.T @ centred)[1][:, 0]
    turn = rotation_about(normal, rng.uniform(0.0, 2 * np.pi)) @ _rotation_between(
        unit(own), normal
    )
    return plane, centre + centred @ turn.T


def _tipped(path: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    axis = np.array([np.cos(a := rng.uniform(0, 2 * np.pi)), 0.0, np.sin(a)])
    centre = path.mean(axis=0)
    return centre + (path - centre) @ rotation_about(axis, rng.uniform(0.0, TILT)).T


def _sized(
    path: np.ndarray, shape: FlightShape, body: Body, rng: np.random.Generator
) -> tuple[float, np.ndarray]:
    extent = max(float(np.ptp(path, axis=0).max()), 1e-6)
    if shape is FlightShape.STILL:
        k = STILL_SCALE * rng.uniform(*STEADINESS)
        return k * extent, k * (path - path[0])
    size = rng.uniform(*ARM_SIZE) * body.scale
    return size, size / extent * (path - path[0])


def _warp(u: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    return np.clip(u, 0.0, 1.0) ** rng.uniform(0.7, 1.4)


def _resampled(times: np.ndarray, path: np.ndarray, n: int, rng) -> np.ndarray:
    """``path`` on ``n`` evenly spaced samples of its own clock, through a time warp."""
    u = (times - times[0]) / max(times[-1] - times[0], 1e-9)
    at = _warp(np.linspace(0.0, 1.0, n), rng)
    return np.column_stack([np.interp(at, u, path[:, k]) for k in range(3)])


def _timed(
    times: np.ndarray,
    path: np.ndarray,
    shape: FlightShape,
    rng: np.random.Generator,
    may_repeat: bool,
) -> tuple[int, np.ndarray, float]:
    """(repeats, the stroke on the DT grid, its seconds)."""
    extent = float(np.ptp(path, axis=0).max())
    closed = float(np.linalg.norm(path[-1] - path[0])) <= CLOSED * extent
    if shape is FlightShape.STROKE and rng.random() < REPEATED and may_repeat:
        repeats = int(rng.choice([3, 5]))
        pieces = []
        for k in range(repeats):
            piece = _resampled(times, path, samples(rng.uniform(*REPEAT_SECONDS)), rng)
            pieces.append(piece if k % 2 == 0 else piece[::-1])
        stroke = np.concatenate([pieces[0], *(p[1:] for p in pieces[1:])])
        return repeats, stroke, (len(stroke) - 1) * DT
    if shape is FlightShape.PLANAR and closed and rng.random() < REPEATED:
        rounds = rng.uniform(1.3, 2.2)
        whole = int(np.ceil(rounds))
        looped = np.concatenate([path, *(path[1:] for _ in range(whole - 1))])
        loop_times = np.arange(len(looped)) * (times[-1] - times[0]) / max(len(path) - 1, 1)
        keep = max(int(len(looped) * rounds / whole), 4)
        seconds = rounds * rng.uniform(*TURN_SECONDS)
        stroke = _resampled(loop_times[:keep], looped[:keep], samples(seconds), rng)
        return 1, stroke, (len(stroke) - 1) * DT
    stroke = _resampled(times, path, samples(rng.uniform(*STROKE_SECONDS)), rng)
    return 1, stroke, (len(stroke) - 1) * DT


def place_in_front(path: np.ndarray, body: Body, side: str, rng: np.random.Generator) -> np.ndarray:
    """A figure ``(n, 3)`` moved to a drawn place in front of ``side``'s shoulder (module
    docstring, step 7), pulled in where it is out of reach."""
    reach = body.reach
    shoulder = body.shoulder(side)
    centre = shoulder + reach * np.array(
        [SIDES[side] * rng.uniform(*OUTWARD), rng.uniform(*ELEVATION), rng.uniform(*REACH)]
    )
    middle = 0.5 * (path.max(axis=0) + path.min(axis=0))
    placed = path - middle + centre
    limit = 0.95 * reach
    # Out of reach: move the whole figure towards the shoulder (a person steps their drawing
    # in), then pull in what still sticks out (the arm stops at its reach).
    for _ in range(8):
        distance = np.linalg.norm(placed - shoulder, axis=1)
        excess = float(distance.max()) - limit
        if excess <= 0:
            break
        inwards = shoulder - placed.mean(axis=0)
        placed = placed + unit(inwards) * min(excess, float(np.linalg.norm(inwards)))
    offset = placed - shoulder
    distance = np.linalg.norm(offset, axis=1, keepdims=True)
    return np.where(distance > limit, shoulder + offset * (limit / distance), placed)


def repeatable(library: Sequence[JointTrack]) -> frozenset[str]:
    """The behaviours a person may repeat to and fro (:func:`recogniser.flight_shape.
    repeatable`, on the library's normalised flights)."""
    from recogniser.config import RecogniserConfig
    from recogniser.pipeline import prepare_flights

    labels = [str(f.label) for f in library]
    return repeatable_behaviours(prepare_flights(library, RecogniserConfig()), labels)
