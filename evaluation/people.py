"""A generator of varied people who mime quadrotor behaviours inside everyday motion, seen
through an imperfect tracker, with the ground truth of every mime and every non-mime span.

Independent of :mod:`tracker.scripted_mime` (its own body, strokes and timing) and much wider,
so that the recogniser is judged on people it was not shaped around. Placed in
``evaluation/``, not ``tracker/``: it is an instrument of the evaluation, whose test seeds
(:mod:`evaluation.splits`) must never reach a tuning loop, not a stand-in tracker the product
ships.

Model
-----
* **Person** (:class:`Person`): height 1.10-1.50 m (a child, 20 %) or about 1.72 m (adults,
  sd 0.09, 1.50-1.95 m), bone lengths and habits from it (:mod:`evaluation.body`); miming
  with the left hand in 25 %; standing 1.5-4.0 m from the camera, up to 0.3 x that to either
  side, turned up to 35 degrees from facing it; camera 0.7-1.6 m above the floor, pitched
  up to 8 degrees; swaying 0.5-3 cm.
* **Mimes** (:mod:`evaluation.strokes`): each episode is a preparation from wherever the hand
  is (0.3-1.0 s), a hold before the stroke (none in 35 %, else 0.1-1.0 s), the stroke, a hold
  after it (likewise), a retraction to rest (0.3-1.2 s). Hovers have no holds (the stroke is
  the hold). The other hand hangs, or rests on the hip (15 %).
* **Everyday motion** (:mod:`evaluation.everyday`) between and around mimes, and walking:
  walking up to the spot at the start (50 % of mime sessions), or to a new spot (15 % before
  a mime), at 0.8-1.4 m/s with a step bob and arm swing.
* **Tracker** (:class:`~evaluation.tracking.TrackerModel`, drawn per session): 15-30
  frames/s with timing jitter, 1-3 cm noise, spikes, drop-outs with no frames, lost hands,
  and trackers that send no torso (the thesis's) or list a torso or neck they never send.

Every draw comes from one ``np.random.Generator`` seeded by ``seed`` (and the kind of session,
so mime and everyday sessions of the same seed differ). Ground truth times are on the track's
clock (the first frame is at 0 s).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from recogniser.track import JointTrack
from recogniser.types import BEHAVIOURS, HOVER

from . import everyday, strokes
from .body import Body, place, yaw_matrix
from .motion import DT, hold, samples, smoothstep, transfer
from .tracking import IDEAL_TRACKER, TrackerModel, observe
from .truth import MimeTruth, NonMimeSpan

__all__ = ["IDEAL_TRACKER", "Person", "Session", "TrackerModel", "everyday_session", "mime_session"]

LEFT_HANDED = 0.25
_MIME_KIND, _EVERYDAY_KIND = 1, 2


@dataclass(frozen=True)
class Person:
    """Who mimes and where they stand (the hips; metres, radians, canonical camera frame)."""

    body: Body
    side: str
    distance: float
    lateral: float
    yaw: float
    camera_height: float
    camera_pitch: float
    sway: float

    @classmethod
    def draw(cls, rng: np.random.Generator) -> Person:
        if rng.random() < 0.2:
            height = rng.uniform(1.10, 1.50)
        else:
            height = float(np.clip(rng.normal(1.72, 0.09), 1.50, 1.95))
        distance = rng.uniform(1.5, 4.0)
        return cls(
            body=Body.of_height(height, rng),
            side="left" if rng.random() < LEFT_HANDED else "right",
            distance=float(distance),
            lateral=float(rng.uniform(-0.3, 0.3) * distance),
            yaw=float(np.radians(rng.uniform(-35.0, 35.0))),
            camera_height=float(rng.uniform(0.7, 1.6)),
            camera_pitch=float(np.radians(rng.uniform(-8.0, 8.0))),
            sway=float(rng.uniform(0.005, 0.03)),
        )

    @property
    def hand(self) -> str:
        return f"hand_{self.side}"

    def spot(self) -> np.ndarray:
        """Where the hips are, in the camera frame (the camera looks along -z)."""
        return np.array([self.lateral, 0.5 * self.body.height - self.camera_height, -self.distance])


@dataclass(frozen=True)
class Session:
    """A generated recording and its ground truth."""

    track: JointTrack
    mimes: tuple[MimeTruth, ...]
    non_mimes: tuple[NonMimeSpan, ...]
    person: Person
    tracker: TrackerModel
    seed: int


class Timeline:
    """The session being built on the DT grid: both hands (body frame), hips and yaw.

    Shared with :mod:`evaluation.flight_mimes`, whose strokes are traced flights: a mime is
    a drawn :class:`~evaluation.strokes.Stroke` performed in an episode (:meth:`perform`).
    """

    def __init__(
        self,
        person: Person,
        rng: np.random.Generator,
        ranges: strokes.StrokeRanges = strokes.DEFAULT_RANGES,
    ):
        self.person, self.body, self.rng = person, person.body, rng
        self.ranges = ranges
        self.left: list[np.ndarray] = []
        self.right: list[np.ndarray] = []
        self.root: list[np.ndarray] = []
        self.yaw: list[np.ndarray] = []
        self.spot, self.facing = person.spot(), person.yaw
        self.hands = (self.body.rest_hand("left"), self.body.rest_hand("right"))
        self.spans: list[NonMimeSpan] = []
        self.mimes: list[MimeTruth] = []
        self.n = 0

    @property
    def now(self) -> float:
        return self.n * DT

    def add(self, left: np.ndarray, right: np.ndarray, root=None, yaw=None) -> None:
        n = min(len(left), len(right))
        self.left.append(left[:n])
        self.right.append(right[:n])
        self.root.append(np.repeat(self.spot[None], n, 0) if root is None else root[:n])
        self.yaw.append(np.full(n, self.facing) if yaw is None else yaw[:n])
        self.hands = (left[n - 1], right[n - 1])
        self.n += n

    def act(self, label: str) -> None:
        """An everyday act, by the dominant hand mostly."""
        side = self.person.side if self.rng.random() < 0.8 else _other(self.person.side)
        start = self.now
        self.add(*everyday.everyday_act(label, self.body, side, self.hands, self.rng))
        self.spans.append(NonMimeSpan(label, start, self.now))

    def rest(self, seconds: float) -> None:
        start = self.now
        self.add(*everyday.rest(self.body, self.hands, seconds, self.rng))
        self.spans.append(NonMimeSpan(everyday.REST, start, self.now))

    def walk(self, start_spot: np.ndarray, end_spot: np.ndarray, end_yaw: float) -> None:
        """Walk from ``start_spot`` to ``end_spot`` facing the way, then turn to ``end_yaw``."""
        rng, body = self.rng, self.body
        spans_start = self.now
        self.add(*everyday.rest(body, self.hands, 0.2, rng))  # arms down first
        travel = end_spot - start_spot
        distance = float(np.hypot(travel[0], travel[2]))
        seconds = max(distance / rng.uniform(0.8, 1.4), 0.5)
        n = samples(seconds)
        t = np.arange(n) * DT
        s = smoothstep(np.linspace(0, 1, n)) * 0.3 + np.linspace(0, 1, n) * 0.7
        root = start_spot + s[:, None] * travel
        step_hz = rng.uniform(1.6, 2.1)
        root[:, 1] += rng.uniform(0.02, 0.04) * 0.5 * (1 - np.cos(2 * np.pi * step_hz * t))
        heading = float(np.arctan2(travel[0], travel[2]))
        turn = np.clip(t / 0.4, 0, 1)
        yaw = self.facing + smoothstep(turn) * _angle(heading - self.facing)
        # Arms swing in opposition at half the step rate.
        swing = rng.uniform(0.08, 0.20) * np.sin(np.pi * step_hz * t)
        left = body.rest_hand("left") + np.outer(swing, [0, 0, 1])
        right = body.rest_hand("right") - np.outer(swing, [0, 0, 1])
        self.spot = end_spot
        self.add(left, right, root, yaw)
        # Arrived: turn to face ``end_yaw`` while the arms settle.
        turn_s = rng.uniform(0.4, 0.8)
        turn_n = samples(turn_s)
        yaw_turn = heading + smoothstep(np.linspace(0, 1, turn_n)) * _angle(end_yaw - heading)
        self.add(
            transfer(self.hands[0], body.rest_hand("left"), turn_s, rng),
            transfer(self.hands[1], body.rest_hand("right"), turn_s, rng),
            yaw=yaw_turn,
        )
        self.facing = end_yaw
        self.spans.append(NonMimeSpan(everyday.WALK, spans_start, self.now))

    def mime(self, behaviour: str) -> None:
        stroke = strokes.DRAW[behaviour](self.body, self.person.side, self.rng, self.ranges)
        self.perform(stroke, holds=behaviour != HOVER)

    def perform(self, stroke: strokes.Stroke, holds: bool = True, mime: bool = True) -> None:
        """One mime episode of ``stroke`` by the person's miming hand: a preparation from
        wherever the hand is (0.3-1.0 s), a hold before the stroke and one after it (each
        none in 35 %, else 0.1-1.0 s; none at all unless ``holds``), the stroke, a
        retraction to rest (0.3-1.2 s); the other hand hangs, or rests on the hip (15 %).
        Not a ``mime`` (a drawn shape that means nothing to the drone): the whole episode is
        a non-mime span labelled with the stroke's name."""
        rng, body, side = self.rng, self.body, self.person.side
        behaviour = stroke.behaviour
        other = _other(side)
        other_at = body.rest_hand(other)
        if rng.random() < 0.15:  # the other hand on the hip
            other_at = body.shoulder(other) * [1.15, 0.0, 0.0] + [0.0, 0.02 * body.scale, 0.0]
        hands = dict(zip(("left", "right"), self.hands, strict=True))
        episode_start = self.now
        seconds = rng.uniform(0.3, 1.0)
        self.pair(
            side,
            transfer(hands[side], stroke.path[0], seconds, rng),
            transfer(hands[other], other_at, seconds, rng),
        )
        held = [0.0, 0.0]
        if holds and rng.random() > 0.35:
            held[0] = self.hold_hand(side, stroke.path[0], rng.uniform(0.1, 1.0), other_at)
        start = self.now
        self.pair(side, stroke.path, hold(other_at, stroke.seconds + DT, rng))
        end = self.now - DT
        if holds and rng.random() > 0.35:
            held[1] = self.hold_hand(side, stroke.path[-1], rng.uniform(0.1, 1.0), other_at)
        seconds = rng.uniform(0.3, 1.2)
        self.pair(
            side,
            transfer(stroke.path[-1], body.rest_hand(side), seconds, rng),
            transfer(self.hands[0 if other == "left" else 1], body.rest_hand(other), seconds, rng),
        )
        if not mime:
            self.spans.append(NonMimeSpan(behaviour, episode_start, self.now))
            return
        detail = {**stroke.detail, "hold_before": held[0], "hold_after": held[1]}
        if "normal" in detail:  # a circle: its plane and centre as the camera sees them
            detail["normal"] = self._to_camera(np.asarray(detail["normal"]))
            detail["centre"] = self._to_camera(np.asarray(detail["centre"]) - body.torso_joint)
        self.mimes.append(
            MimeTruth(behaviour, start, end, episode_start, self.now, self.person.hand, detail)
        )

    def pair(self, side: str, mover: np.ndarray, other: np.ndarray) -> None:
        """Add the miming hand's ``mover`` path and the other hand's, cut to the shorter."""
        n = min(len(mover), len(other))
        mover, other = mover[:n], other[:n]
        self.add(*((mover, other) if side == "left" else (other, mover)))

    def hold_hand(
        self, side: str, point: np.ndarray, seconds: float, other_at: np.ndarray
    ) -> float:
        """Hold the miming hand at ``point``; returns the seconds actually held."""
        before = self.n
        self.pair(side, hold(point, seconds, self.rng), hold(other_at, seconds + DT, self.rng))
        return (self.n - before) * DT

    def _to_camera(self, vector: np.ndarray) -> tuple[float, ...]:
        """A body-frame direction as the camera sees it (the yaw, then the camera's pitch)."""
        world = _pitch_matrix(self.person.camera_pitch) @ yaw_matrix(self.facing) @ vector
        return tuple(float(v) for v in world)

    def positions(self) -> tuple[np.ndarray, np.ndarray]:
        """Times ``(N,)`` and every joint ``(N, J, 3)`` in the camera frame on the DT grid."""
        left, right = np.concatenate(self.left), np.concatenate(self.right)
        root, yaw = np.concatenate(self.root), np.concatenate(self.yaw)
        root = root + _sway(len(root), self.person.sway, self.rng)
        world = place(self.body.joints(left, right), root, yaw)
        world = world @ _pitch_matrix(self.person.camera_pitch).T
        return np.arange(len(root)) * DT, world


def _other(side: str) -> str:
    return "left" if side == "right" else "right"


def _angle(angle: float) -> float:
    """An angle wrapped to (-pi, pi]."""
    return float((angle + np.pi) % (2 * np.pi) - np.pi)


def _pitch_matrix(pitch: float) -> np.ndarray:
    """The camera pitched down by ``pitch``: the scene turns up about the camera's x axis."""
    c, s = np.cos(pitch), np.sin(pitch)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, s], [0.0, -s, c]])


def _sway(n: int, std: float, rng: np.random.Generator) -> np.ndarray:
    t = np.arange(n) * DT
    sway = np.zeros((n, 3))
    for axis in (0, 2):
        for _ in range(3):
            sway[:, axis] += np.sin(2 * np.pi * rng.uniform(0.05, 0.3) * t + rng.uniform(0, 6.3))
    return std * sway / np.sqrt(3)


def mime_session(
    seed: int,
    *,
    n_mimes: int = 5,
    tracker: TrackerModel | None = None,
    everyday_motion: bool = True,
    ranges: strokes.StrokeRanges = strokes.DEFAULT_RANGES,
    person: Person | None = None,
) -> Session:
    """A person miming ``n_mimes`` behaviours (each of the five in turn, in a drawn order),
    with everyday motion between and around them when ``everyday_motion``.

    Parameters
    ----------
    seed : int
        The session (:data:`evaluation.splits.TUNING_SEEDS` or ``TEST_SEEDS``).
    n_mimes : int
        Mimes to perform; the five behaviours cycle in a drawn order.
    tracker : TrackerModel, optional
        Replace the drawn tracker (:data:`IDEAL_TRACKER` to see the motion itself).
    everyday_motion : bool
        Walk up, and act (scratch, wave, point...) between mimes, half the time each.
    ranges : StrokeRanges
        Stroke sizes and places (:data:`evaluation.strokes.DEFAULT_RANGES`, the
        evaluation's; :data:`~evaluation.strokes.WIDE` only to fit the rejection on).
    person : Person, optional
        Replace the drawn person (another session of the same person: enrolment's
        held-out takes, :mod:`evaluation.enrolment`).
    """
    rng = np.random.default_rng([int(seed), _MIME_KIND])
    drawn_person = Person.draw(rng)
    person = person or drawn_person
    drawn_tracker = TrackerModel.draw(rng)
    timeline = Timeline(person, rng, ranges)
    order = [str(b) for b in rng.permutation(BEHAVIOURS)]
    if everyday_motion and rng.random() < 0.5:
        walk_up(timeline)
    else:
        timeline.rest(rng.uniform(1.5, 2.5))
    for k in range(n_mimes):
        if everyday_motion and rng.random() < 0.15:
            walk_aside(timeline)
        if everyday_motion and rng.random() < 0.5:
            timeline.act(everyday.choose_act(rng))
        timeline.rest(rng.uniform(0.3, 3.0))
        timeline.mime(order[k % len(order)])
    timeline.rest(rng.uniform(1.5, 3.0))
    if everyday_motion and rng.random() < 0.5:
        timeline.act(everyday.choose_act(rng))
        timeline.rest(rng.uniform(0.5, 1.5))
    return observe_session(timeline, tracker or drawn_tracker, int(seed))


def everyday_session(
    seed: int, *, seconds: float = 60.0, tracker: TrackerModel | None = None
) -> Session:
    """A person doing everyday things (no mimes) for about ``seconds``: acts, rests and walks."""
    rng = np.random.default_rng([int(seed), _EVERYDAY_KIND])
    person = Person.draw(rng)
    drawn_tracker = TrackerModel.draw(rng)
    timeline = Timeline(person, rng)
    timeline.rest(rng.uniform(0.5, 1.5))
    while timeline.now < seconds:
        draw = rng.random()
        if draw < 0.1:
            walk_aside(timeline)
        elif draw < 0.2:
            timeline.rest(rng.uniform(0.5, 3.0))
        else:
            timeline.act(everyday.choose_act(rng))
        timeline.rest(rng.uniform(0.1, 0.8))
    return observe_session(timeline, tracker or drawn_tracker, int(seed))


def walk_up(timeline: Timeline) -> None:
    rng, person = timeline.rng, timeline.person
    end = person.spot()
    start = end + [rng.uniform(-1.0, 1.0), 0.0, -rng.uniform(1.0, 2.5)]
    start[2] = max(start[2], -5.5)
    timeline.spot, timeline.facing = start, float(np.arctan2(end[0] - start[0], end[2] - start[2]))
    timeline.walk(start, end, person.yaw)


def walk_aside(timeline: Timeline) -> None:
    """Walk to a new spot 0.5-2 m away that the camera still sees, facing it as before."""
    rng = timeline.rng
    for _ in range(20):
        target = timeline.spot + [rng.uniform(-2.0, 2.0), 0.0, rng.uniform(-1.5, 1.5)]
        step = np.hypot(*(target - timeline.spot)[[0, 2]])
        if 1.5 <= -target[2] <= 4.0 and abs(target[0]) <= 0.3 * -target[2] and step >= 0.5:
            break
    else:
        return
    yaw = float(np.radians(rng.uniform(-35.0, 35.0)))
    timeline.walk(timeline.spot.copy(), target, yaw)


def observe_session(
    timeline: Timeline, tracker: TrackerModel, seed: int, source: str = "people"
) -> Session:
    """Sample the motion as the tracker would and package it with its ground truth."""
    grid, world = timeline.positions()
    times, frames, names = observe(grid, world, tracker, timeline.rng)
    track = JointTrack(times, frames, names, subject=f"{source}-{seed}", source=f"{source}:{seed}")
    mimes = tuple(_with_tracked_fraction(m, track) for m in timeline.mimes)
    return Session(track, mimes, tuple(timeline.spans), timeline.person, tracker, seed)


def _with_tracked_fraction(mime: MimeTruth, track: JointTrack) -> MimeTruth:
    """Record how much of the stroke the tracker saw (frames with the miming hand)."""
    inside = (track.times >= mime.start) & (track.times <= mime.end)
    seen = ~np.isnan(track.joint(mime.hand)[inside, 0])
    expected = max((mime.end - mime.start) * track.frame_rate, 1.0)
    fraction = float(min(seen.sum() / expected, 1.0))
    return replace(mime, detail={**mime.detail, "tracked": fraction})
