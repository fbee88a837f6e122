"""Sessions: a person, a camera and a tracker, and a script of acts with its ground truth.

Every session draws, from its seed alone (``numpy.random.SeedSequence([seed, kind])``, four
independent streams: the scene, the plan, the person's own small motions, the tracker):

* a person (:mod:`.person`), a camera and a spot to stand on (:mod:`.scene`), a tracker
  (:mod:`.sensor`), and a clock origin 0-20 s (tracks need not start at 0);
* an opening: 35 % walking in from outside the view (from the side, 60 %, or 1.5-3 m
  further back) to the spot, else 1-3 s standing idle;
* acts (:mod:`.everyday`, mime and shape episodes :mod:`.episode`); between two episodes
  either an everyday act (50 %) or 0.5-3 s of standing idle;
* a mime is done by the dominant hand 85 % of the time (each mime draws its hand).

Session lengths: :func:`build_mimes` pads with everyday acts to a length drawn in 40-50 s
(never cutting a mime); :func:`build_everyday` is cut to the requested length;
:func:`build_shapes` draws 6-9 different shapes; :func:`build_traces` one trace a flight,
in the given order.

The ground truth: each mime episode is a :class:`~evaluation.truth.MimeTruth`; every other
stretch (an everyday act, the opening, an idle pause, a shape) is one
:class:`~evaluation.truth.NonMimeSpan`; together they tile the session from its clock
origin to the end of the script, with no gap and no overlap.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from evaluation.truth import MimeTruth, NonMimeSpan
from recogniser.joints import JOINTS
from recogniser.track import JointTrack

from .airshapes import SHAPES, draw_shape
from .episode import Stroke, perform
from .everyday import everyday, walk_to
from .mimes import BEHAVIOURS, draw_mime
from .person import HAND_JOINTS, LEFT, RIGHT, draw_person, side_sign
from .scene import draw_scene, level_to_world, rotation_y
from .sensor import draw_tracker, frame_times, observe, sample
from .skeleton import render
from .timeline import RATE, BodyState, Timeline
from .tracing import draw_trace

SOURCE = "evaluation.independent"
_KINDS = {"mime": 1, "everyday": 2, "shapes": 3, "traced": 4}


@dataclass(frozen=True)
class Session:
    """A generated session and its ground truth.

    Attributes
    ----------
    track : JointTrack
        What the simulated tracker delivered (canonical frame), subject
        ``"independent:<kind>:<seed>"``.
    mimes : tuple of MimeTruth
        Every mime, in time order.
    non_mimes : tuple of NonMimeSpan
        Every stretch that is not a mime episode, labelled (``"idle"``, ``"walk_in"``, an
        everyday act of :data:`.everyday.ACTS`, or a shape of :data:`.airshapes.SHAPES`).
    joint_set : str
        The tracker's joint set (:data:`.sensor.JOINT_SETS`).
    """

    track: JointTrack
    mimes: tuple[MimeTruth, ...]
    non_mimes: tuple[NonMimeSpan, ...]
    joint_set: str


@dataclass(frozen=True)
class Act:
    """One act of the script, session clock (for tests and inspection)."""

    label: str
    mime: bool
    start: float
    end: float
    stroke_start: float | None = None
    stroke_end: float | None = None
    hand: str = ""
    detail: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Built:
    """A session with what the tests check it against: ``ideal`` is the exact motion at the
    same frame times (every joint, no noise, nothing lost), ``motion`` the exact motion at
    the script's own 200 samples/s, ``acts`` the whole script."""

    session: Session
    ideal: JointTrack
    motion: JointTrack
    acts: tuple[Act, ...]


def _vector(v: np.ndarray) -> tuple[float, ...]:
    return tuple(float(x) for x in v)


class _Director:
    """Draws one session's people and machines and writes its script, act by act."""

    def __init__(self, seed: int, kind: str):
        if not isinstance(seed, int | np.integer) or seed < 0:
            raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
        streams = np.random.SeedSequence([int(seed), _KINDS[kind]]).spawn(4)
        scene, plan, body, sensor = (np.random.default_rng(s) for s in streams)
        self.kind, self.seed = kind, int(seed)
        self.rng, self.body_rng, self.sensor_rng = plan, body, sensor
        self.person = draw_person(scene)
        self.camera, self.spot = draw_scene(scene, self.person)
        self.tracker = draw_tracker(scene)
        self.origin = round(float(scene.uniform(0.0, 20.0)), 3)
        self.walk_in = bool(plan.random() < 0.35)
        root = self.spot.root
        if self.walk_in:
            if plan.random() < 0.6:
                edge = -self.spot.z * np.tan(self.camera.half_fov_x) + plan.uniform(0.8, 1.5)
                root = np.array(
                    [
                        side_sign(int(plan.integers(2))) * edge,
                        0.0,
                        self.spot.z + plan.uniform(-0.5, 0.5),
                    ]
                )
            else:
                root = root + np.array([plan.uniform(-1.0, 1.0), 0.0, -plan.uniform(1.5, 3.0)])
        heading = (
            float(np.arctan2(*(self.spot.root - root)[[0, 2]])) if self.walk_in else self.spot.yaw
        )
        hands = (self.person.hang if self.walk_in else self.person.rest).copy()
        self.timeline = Timeline(BodyState(hands, root, heading, self.person.lean, 0.0))
        self.acts: list[Act] = []

    # -- acts ---------------------------------------------------------------------------

    def _record(self, label: str, start: float, **rest: Any) -> None:
        self.acts.append(
            Act(
                label,
                rest.pop("mime", False),
                self.origin + start,
                self.origin + self.timeline.now,
                **rest,
            )
        )

    def opening(self) -> None:
        start = self.timeline.now
        if self.walk_in:
            walk_to(self.timeline, self.rng, self.person, self.spot.root, self.spot.yaw)
            self._record("walk_in", start)
        else:
            self.pause(1.0, 3.0)

    def pause(self, low: float = 0.5, high: float = 3.0) -> None:
        start = self.timeline.now
        self.timeline.move_hands(
            self.rng.uniform(0.4, 0.8),
            targets={LEFT: self.person.rest[LEFT], RIGHT: self.person.rest[RIGHT]},
            bow=0.05,
            rng=self.rng,
        )
        self.timeline.hold(self.rng.uniform(low, high))
        self._record("idle", start)

    def everyday(self) -> None:
        start = self.timeline.now
        label = everyday(self.timeline, self.rng, self.person, self.spot, self.camera)
        self._record(label, start)

    def between(self) -> None:
        """What happens between two episodes: an everyday act or a short pause."""
        if self.rng.random() < 0.5:
            self.everyday()
        else:
            self.pause()

    def mime_hand(self) -> int:
        return self.person.dominant if self.rng.random() < 0.85 else 1 - self.person.dominant

    def episode(self, stroke: Stroke, mime: bool) -> None:
        state = self.timeline.state
        times = perform(self.timeline, self.rng, self.person, stroke)
        detail: dict[str, Any] = {
            **stroke.detail,
            **times.timing,
            **self._scene_detail(state.root, state.yaw),
        }
        detail["dominant_hand"] = stroke.side == self.person.dominant
        rotation = rotation_y(state.yaw)
        for name, point in stroke.points_body.items():
            detail[f"{name}_body"] = _vector(point)
            world = level_to_world(self.person, state.root, state.yaw, point)
            detail[f"{name}_camera"] = _vector(self.camera.to_canonical(world))
        for name, axis in stroke.axes_body.items():
            detail[f"{name}_body"] = _vector(axis)
            detail[f"{name}_camera"] = _vector(self.camera.direction_to_canonical(rotation @ axis))
        o = self.origin
        self.acts.append(
            Act(
                stroke.label,
                mime,
                o + times.episode_start,
                o + times.episode_end,
                o + times.start,
                o + times.end,
                HAND_JOINTS[stroke.side],
                detail,
            )
        )

    def _scene_detail(self, root: np.ndarray, yaw: float) -> dict[str, Any]:
        rotation = rotation_y(yaw)
        axes = {
            name: _vector(self.camera.direction_to_canonical(rotation @ axis))
            for name, axis in (
                ("left", np.eye(3)[0]),
                ("up", np.eye(3)[1]),
                ("forward", np.eye(3)[2]),
            )
        }
        p, c = self.person, self.camera
        return {
            "up_camera": axes["up"],
            "forward_camera": axes["forward"],
            "left_camera": axes["left"],
            "distance_m": float(np.hypot(root[0], root[2])),
            "yaw_deg": float(np.degrees(yaw)),
            "camera_height_m": c.height,
            "camera_pitch_deg": float(np.degrees(c.pitch)),
            "camera_roll_deg": float(np.degrees(c.roll)),
            "stature_m": p.stature,
            "child": p.child,
            "handedness": "left" if p.dominant == LEFT else "right",
            "reach_m": p.reach,
            "tracker": self.tracker.kind,
            "frame_rate": self.tracker.rate,
        }

    def pad_to(self, seconds: float, cut: bool = False) -> None:
        """Everyday acts until the script is ``seconds`` long, the last one cut there. A
        script already that long is left as it is, unless ``cut``."""
        padded = False
        while self.timeline.now < seconds:
            self.everyday()
            padded = True
        if (padded or cut) and self.timeline.now > seconds:
            self.cut(seconds)

    def cut(self, seconds: float) -> None:
        """End the script at ``seconds``: later acts go, the act across the cut is trimmed."""
        self.timeline.truncate(seconds)
        end = self.origin + self.timeline.now
        kept = [a for a in self.acts if a.start < end]
        if any(a.mime and a.end > end for a in kept):
            raise ValueError("cannot cut a session inside a mime")
        last = kept[-1]
        if not last.mime:  # a mime that ends right at the cut stays whole
            kept[-1] = Act(last.label, False, last.start, end)
        self.acts = kept

    # -- the result ---------------------------------------------------------------------

    def finish(self) -> Built:
        channels = self.timeline.arrays()
        world = render(self.person, channels, self.body_rng)
        exact_all = self.camera.to_canonical(world)
        end = self.origin + (len(world) - 1) / RATE
        times = frame_times(self.sensor_rng, self.tracker, self.origin, end)
        exact = sample(exact_all, self.origin, times)
        positions, names = observe(self.sensor_rng, self.tracker, self.camera, times, exact)
        subject = f"independent:{self.kind}:{self.seed}"
        track = JointTrack(times, positions, names, subject=subject, source=SOURCE)
        ideal = JointTrack(times, exact, JOINTS, subject=subject, source=f"{SOURCE} (ideal)")
        mimes = tuple(
            MimeTruth(a.label, a.stroke_start, a.stroke_end, a.start, a.end, a.hand, a.detail)  # type: ignore[arg-type]
            for a in self.acts
            if a.mime
        )
        spans = tuple(NonMimeSpan(a.label, a.start, a.end) for a in self.acts if not a.mime)
        session = Session(track, mimes, spans, self.tracker.joint_set)
        clock = self.origin + np.arange(len(world)) / RATE
        motion = JointTrack(clock, exact_all, JOINTS, subject=subject, source=f"{SOURCE} (motion)")
        return Built(session, ideal, motion, tuple(self.acts))


def build_mimes(seed: int, behaviours: Sequence[str] = BEHAVIOURS) -> Built:
    """A person mimes each of ``behaviours`` once, in a random order (~40-50 s)."""
    unknown = [b for b in behaviours if b not in BEHAVIOURS]
    if unknown:
        raise ValueError(f"unknown behaviour(s) {unknown}; known: {', '.join(BEHAVIOURS)}")
    director = _Director(seed, "mime")
    rng = director.rng
    length = rng.uniform(40.0, 50.0)
    director.opening()
    for i, behaviour in enumerate(rng.permutation(np.array(list(behaviours), dtype=object))):
        if i:
            director.between()
        elif rng.random() < 0.5:
            director.everyday()
        side = director.mime_hand()
        director.episode(draw_mime(rng, director.person, str(behaviour), side), mime=True)
    director.pad_to(length)
    return director.finish()


def build_everyday(seed: int, seconds: float = 60.0) -> Built:
    """Everyday motion only, cut to ``seconds``."""
    if not seconds > 1.0 / RATE:
        raise ValueError(f"seconds must be positive, got {seconds!r}")
    director = _Director(seed, "everyday")
    director.opening()
    director.pad_to(seconds, cut=True)
    return director.finish()


def build_shapes(seed: int) -> Built:
    """6-9 different non-circle shapes drawn in the air, between everyday motion."""
    director = _Director(seed, "shapes")
    rng = director.rng
    director.opening()
    count = int(rng.integers(6, 10))
    for i, index in enumerate(rng.choice(len(SHAPES), size=count, replace=False)):
        if i:
            director.between()
        side = director.mime_hand()
        director.episode(draw_shape(rng, director.person, side, SHAPES[int(index)]), mime=False)
    if rng.random() < 0.5:
        director.everyday()
    return director.finish()


def build_traces(
    seed: int,
    flights: Sequence[JointTrack],
    behaviour_of: Callable[[JointTrack], str] | None = None,
) -> Built:
    """One hand traces each flight in turn (:mod:`.tracing`), between everyday motion."""
    if len(flights) == 0:
        raise ValueError("traced_session needs at least one flight")
    labels = [behaviour_of(f) if behaviour_of is not None else f.label for f in flights]
    for flight, label in zip(flights, labels, strict=True):
        if label not in BEHAVIOURS:
            raise ValueError(
                f"flight {flight.source or flight.subject!r} has behaviour {label!r}; give flights "
                f"labelled with one of {', '.join(BEHAVIOURS)} or a behaviour_of"
            )
    director = _Director(seed, "traced")
    director.opening()
    for i, (flight, label) in enumerate(zip(flights, labels, strict=True)):
        if i:
            director.between()
        side = director.mime_hand()
        director.episode(
            draw_trace(director.rng, director.person, side, flight, str(label)), mime=True
        )
    director.pause()
    return director.finish()


__all__ = [
    "RIGHT",
    "Act",
    "Built",
    "Session",
    "build_everyday",
    "build_mimes",
    "build_shapes",
    "build_traces",
]
