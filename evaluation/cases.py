"""The evaluation's recordings with their ground truth: real data by part, the people
generator by seed, and our own scripted person.

A :class:`Case` is one track, the mimes in it and the non-mime spans around them, and the
seconds of non-mime motion it exposes. The ground truth of real data is derived here:

* **Whole real takes of non-mime motion** (MSRC-12 sequences, UTKinect takes, MSR Action3D
  actions other than a09, LabanotationSuite takes other than ``Ges04_comehere``): every
  second is non-mime. Spans carry the action's label (UTKinect: its labelled segments, the
  stretches between them "(between actions)"). Exposure is the tracked time: frame steps
  longer than the stream's ``max_gap`` (0.5 s) do not count, as in
  ``bench.false_command_bench``.
* **Real mimes** (MSR Action3D a09 "draw circle" takes: circle; ``Ges04_comehere``: summon).
  Nobody marked their strokes, so the stroke is taken from the data: the moving hand is the
  one (relative to the torso) that goes farthest from where it starts, and the stroke runs
  from the first to the last frame in which it is at least a quarter of that farthest
  distance away. That keeps a big frontal circle whose bottom passes near the resting hand
  (s04) whole, and leaves out most of the raising and lowering. The episode is the whole take.
* **Short takes are padded** (MSR Action3D, 1.6-3.5 s; LabanotationSuite): the first frame is
  held for 1.5 s before and the last for 1.5 s after, at the take's frame rate, as if the
  person stood still (the takes start and end with the arms down). Without it the stream
  would still be warming up when a stroke starts, and a command due within a second of the
  stroke's end could not be emitted because the recording has ended. Padding never counts as
  exposure.

Sources, their parts and their seeds are fixed in :mod:`evaluation.splits`.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from recogniser.track import JointTrack
from recogniser.types import CIRCLE, SUMMON
from tracker.importers import (
    CIRCLE_ACTION,
    load_kinect2,
    load_msr_action3d,
    load_msrc12,
    load_utkinect,
    load_utkinect_labels,
)

from . import people
from .splits import TEST_SEEDS, Dataset, Part, SplitError, part_of, seeds, tuning_seeds
from .truth import MimeTruth, NonMimeSpan

PAD_SECONDS = 1.5
STROKE_FRACTION = 0.25
MAX_GAP = 0.5
BETWEEN = "(between actions)"
COMEHERE = "Ges04_comehere.csv"
LABANOTATION = "LabanotationSuite_Kinect2_demos"


@dataclass(frozen=True)
class Case:
    """One recording to evaluate: track, ground truth, exposure (seconds of non-mime motion).

    In the generator's and the scripted sessions every second outside the mime episodes is a
    labelled non-mime span (rest, walking, waving...), so their exposure is the spans' total.
    """

    name: str
    track: JointTrack
    mimes: tuple[MimeTruth, ...] = ()
    non_mimes: tuple[NonMimeSpan, ...] = ()
    exposure: float | None = None
    """Seconds of non-mime motion; ``None``: the non-mime spans' total."""
    group: str = ""
    """A subgroup to break results down by (the generator's tracker joint set)."""


def tracked_seconds(times: np.ndarray, max_gap: float = MAX_GAP) -> float:
    """Seconds covered by frames, leaving out steps longer than ``max_gap``."""
    steps = np.diff(times)
    return float(steps[steps <= max_gap].sum())


def pad(track: JointTrack, seconds: float = PAD_SECONDS) -> JointTrack:
    """The track with its first frame held ``seconds`` before and its last ``seconds`` after
    (at least: whole frames at the track's median rate)."""
    period = 1.0 / track.frame_rate
    n = int(np.ceil(seconds / period - 1e-6))  # at least ``seconds``
    before = track.times[0] - period * np.arange(n, 0, -1)
    after = track.times[-1] + period * np.arange(1, n + 1)
    positions = np.concatenate(
        [
            np.repeat(track.positions[:1], n, 0),
            track.positions,
            np.repeat(track.positions[-1:], n, 0),
        ]
    )
    return JointTrack(
        np.concatenate([before, track.times, after]),
        positions,
        track.joint_names,
        label=track.label,
        subject=track.subject,
        source=track.source,
    )


def stroke_of(track: JointTrack, fraction: float = STROKE_FRACTION) -> tuple[str, float, float]:
    """The moving hand of a real single-mime take and its stroke (see the module docstring)."""
    reach = {}
    for hand in ("hand_left", "hand_right"):
        relative = track.joint(hand) - track.joint("torso")
        rest = np.nanmedian(relative[:3], axis=0)
        reach[hand] = np.linalg.norm(relative - rest, axis=1)
    hand = max(reach, key=lambda h: float(np.nanmax(reach[h])))
    away = np.flatnonzero(reach[hand] >= fraction * np.nanmax(reach[hand]))
    return hand, float(track.times[away[0]]), float(track.times[away[-1]])


def real_mime(name: str, track: JointTrack, behaviour: str) -> Case:
    hand, start, end = stroke_of(track)
    padded = pad(track)
    truth = MimeTruth(behaviour, start, end, padded.times[0], padded.times[-1], hand)
    return Case(name, padded, (truth,))


def real_non_mime(
    name: str, track: JointTrack, spans: Sequence[NonMimeSpan] = (), padded: bool = False
) -> Case:
    """A take of non-mime motion: ``spans`` if given (they must cover it), else one span of
    the take's label over the whole (padded) track."""
    exposure = tracked_seconds(track.times)
    shown = pad(track) if padded else track
    if not spans:
        spans = (NonMimeSpan(track.label or name, shown.times[0], shown.times[-1]),)
    return Case(name, shown, (), tuple(spans), exposure)


# --- sources ------------------------------------------------------------------------------


def msr_action3d(data: Path, part: Part, circles: bool) -> Iterator[Case]:
    """MSR Action3D takes of ``part``: the a09 circles (``circles``) or every other action."""
    for file in sorted((data / "MSRAction3D").glob("a*_s*_e*_skeleton3D.txt")):
        track = load_msr_action3d(file)
        if part_of(Dataset.MSR_ACTION3D, track.subject) is not part:
            continue
        name = file.name.removesuffix("_skeleton3D.txt")
        if (track.label == CIRCLE_ACTION) != circles:
            continue
        yield real_mime(name, track, CIRCLE) if circles else real_non_mime(name, track, padded=True)


def labanotation(data: Path, comehere: bool) -> Iterator[Case]:
    """LabanotationSuite takes (test only): ``Ges04_comehere`` as a summon, or the others."""
    for file in sorted((data / LABANOTATION).glob("Ges*.csv")):
        if (file.name == COMEHERE) != comehere:
            continue
        name = file.stem.split("_", 1)[1]
        track = load_kinect2(file).relabelled(name)
        yield (
            real_mime(name, track, SUMMON) if comehere else real_non_mime(name, track, padded=True)
        )


_MSRC_FILE = re.compile(r"_(p\d+)\.csv\.xz$")


def msrc12(data: Path, part: Part, every: int = 1) -> Iterator[Case]:
    """MSRC-12 sequences of ``part`` (every ``every``-th file, for a quick run)."""
    files = sorted((data / "MSRC12" / "data").glob("*.csv.xz"))
    files = [f for f in files if _part_from_name(f, _MSRC_FILE, Dataset.MSRC12) is part]
    for file in files[::every]:
        track = load_msrc12(file)
        yield real_non_mime(file.name.removesuffix(".csv.xz"), track)


_UTK_FILE = re.compile(r"joints_(s\d+)_e\d+\.txt$")


def utkinect(data: Path, part: Part) -> Iterator[Case]:
    """UTKinect takes of ``part``, spans from the corrected action labels."""
    folder = data / "UTKinect_Action3D" / "joints"
    labels = load_utkinect_labels(folder / "actionLabel_modified.txt")
    for file in sorted(folder.glob("joints_s*_e*.txt")):
        if _part_from_name(file, _UTK_FILE, Dataset.UTKINECT) is not part:
            continue
        take = file.stem.removeprefix("joints_")
        track = load_utkinect(file)
        spans = sorted(
            (NonMimeSpan(s.label, s.first / 30.0, s.last / 30.0) for s in labels.get(take, [])),
            key=lambda span: span.start,
        )
        yield real_non_mime(take, track, [*spans, *_between(spans, track)])


def _between(spans: Sequence[NonMimeSpan], track: JointTrack) -> list[NonMimeSpan]:
    """The stretches of a take outside its labelled actions."""
    gaps, cursor = [], float(track.times[0])
    for span in spans:
        if span.start > cursor:
            gaps.append(NonMimeSpan(BETWEEN, cursor, span.start))
        cursor = max(cursor, span.end)
    if float(track.times[-1]) > cursor:
        gaps.append(NonMimeSpan(BETWEEN, cursor, float(track.times[-1])))
    return gaps


def _part_from_name(file: Path, pattern: re.Pattern, dataset: Dataset) -> Part | None:
    match = pattern.search(file.name)
    return part_of(dataset, match.group(1)) if match else None


def generated_mimes(part: Part, count: int) -> Iterator[Case]:
    """People generator mime sessions: the first ``count`` seeds of ``part``."""
    for seed in seeds(part, count):
        session = people.mime_session(seed)
        yield Case(
            f"people:{seed}",
            session.track,
            session.mimes,
            session.non_mimes,
            group=session.tracker.joint_set,
        )


def generated_everyday(part: Part, count: int, seconds: float = 60.0) -> Iterator[Case]:
    """People generator everyday sessions (no mimes), ``seconds`` long each."""
    for seed in seeds(part, count):
        session = people.everyday_session(seed, seconds=seconds)
        yield Case(
            f"everyday:{seed}",
            session.track,
            (),
            session.non_mimes,
            group=session.tracker.joint_set,
        )


def scripted(seeds_: range) -> Iterator[Case]:
    """:func:`tracker.scripted_mime.scripted_session` seeds (0-19: what the gates were tuned on).

    Its segments give only strokes; the episode is taken as 1.2 s before (the longest
    preparation and hold) to 1.3 s after (the longest hold and retraction), and the time
    between episodes as rest.
    """
    from tracker.scripted_mime import scripted_session

    for seed in seeds_:
        track, segments = scripted_session(random_state=seed)
        mimes = tuple(
            MimeTruth(
                s.behaviour,
                s.start,
                s.end,
                max(s.start - 1.2, float(track.times[0])),
                min(s.end + 1.3, float(track.times[-1])),
                "hand_right",
            )
            for s in segments
        )
        rests, cursor = [], float(track.times[0])
        for mime in mimes:
            rests.append(NonMimeSpan("rest", cursor, mime.episode_start))
            cursor = mime.episode_end
        rests.append(NonMimeSpan("rest", cursor, float(track.times[-1])))
        yield Case(f"scripted:{seed}", track, mimes, tuple(rests))


def session_case(name: str, session) -> Case:
    """A generated session (:class:`evaluation.people.Session`) as a case."""
    return Case(
        name, session.track, session.mimes, session.non_mimes, group=session.tracker.joint_set
    )


def flight_mimes(
    seeds_: Iterable[int], library: Sequence[JointTrack], part: Part = Part.TUNING
) -> Iterator[Case]:
    """Flight-mime sessions (:func:`evaluation.flight_mimes.flight_session`) tracing
    ``library``'s flights; tuning seeds are what the rejection is fitted on, test seeds
    (``part`` test) only say how well it fits flight-mimes it never saw."""
    from .flight_mimes import flight_session, flight_shapes

    shapes = flight_shapes(library)
    for seed in _part_seeds(seeds_, part):
        yield session_case(f"flights:{seed}", flight_session(seed, library, shapes=shapes))


def drawn_shapes(seeds_: Iterable[int], part: Part = Part.TUNING) -> Iterator[Case]:
    """Sessions of shapes drawn in the air (:func:`evaluation.drawn_shapes.shapes_session`);
    tuning seeds are fitted on, test seeds only reported."""
    from .drawn_shapes import shapes_session

    for seed in _part_seeds(seeds_, part):
        yield session_case(f"shapes:{seed}", shapes_session(seed))


def _part_seeds(seeds_: Iterable[int], part: Part) -> list[int]:
    chosen = [int(s) for s in seeds_]
    if part is Part.TUNING:
        return tuning_seeds(chosen)
    outside = [s for s in chosen if s not in TEST_SEEDS]
    if outside:
        raise SplitError(f"seeds {outside[:5]} are not test seeds")
    return chosen


def independent(kind: str, count: int, flights: Sequence[JointTrack] = ()) -> Iterator[Case]:
    """The independent people generator's sessions (:mod:`evaluation.independent`, written
    without reading :mod:`evaluation.people`; test only: nothing is ever chosen on it):
    ``kind`` ``"mimes"``, ``"everyday"``, ``"shapes"`` or ``"traced"`` (session ``k`` a
    hand tracing ``flights[k]``), seeds ``0..count - 1``."""
    from . import independent as generator

    for seed in range(count):
        if kind == "mimes":
            session = generator.mime_session(seed)
        elif kind == "everyday":
            session = generator.everyday_session(seed)
        elif kind == "shapes":
            session = generator.shapes_session(seed)
        elif kind == "traced":
            session = generator.traced_session(seed, [flights[seed % len(flights)]])
        else:
            raise ValueError(f"unknown kind of independent session {kind!r}")
        yield Case(
            f"independent {kind}:{seed}",
            session.track,
            session.mimes,
            session.non_mimes,
            group=session.joint_set,
        )
