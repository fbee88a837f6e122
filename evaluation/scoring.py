"""Scoring emitted behaviours against ground truth: hits, wrong behaviours, misses, latency,
and false commands per hour, false motion apart from false hovers.

The scorer knows nothing of how the emissions were produced: it takes a list of
:class:`Emission` (a time and a behaviour, the moment a decision *changes to* a behaviour) and
the :mod:`evaluation.truth` of the recording. The offline stream
(:func:`recogniser.streaming.run_stream`) and the deployed service's intents are scored by the
same code.

Matching (documented in ``docs/evaluation-people.md``)
------------------------------------------------------
* A mime's **matching window** is ``[stroke start - before, stroke end + after]``, both ends
  included; by default ``before = 0`` and ``after = 1.0 s``: a command is due during the
  stroke or within a second of its end (the issue's latency target is 0.5 s median).
* Mimes are matched in order of their stroke start, each emission to at most one mime. A mime
  is a **hit** if an unmatched emission of its behaviour falls in its window (the first such
  one); otherwise **wrong** if an emission of another behaviour does (the first such one);
  otherwise **missed**. Latency is the hit's time minus the stroke end (negative when the
  command came before the stroke ended).
* Every other emission is attributed by its time: inside a mime's **episode** (preparation
  to retraction, or to the end of its window if that is later) it is an **extra around a
  mime** (say, a hover emitted while the hand is held before a take-off); inside a
  :class:`~evaluation.truth.NonMimeSpan` it is a **false command**; outside both it is a false
  command too, labelled ``"(unlabelled)"`` (harm is harm; the sources label every second, so
  none are expected).
* False commands are split into **false motion** (take-off, land, summon, circle: they move
  the drone) and **false hover** (stops it), each per hour of non-mime exposure.
"""

from __future__ import annotations

import statistics
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from enum import StrEnum

from scipy import stats

from recogniser.types import CIRCLE, LAND, SUMMON, TAKE_OFF

from .truth import MimeTruth, NonMimeSpan

MOTION_BEHAVIOURS: frozenset[str] = frozenset({TAKE_OFF, LAND, SUMMON, CIRCLE})
"""Behaviours that move the drone; a false one is worse than a false hover."""

UNLABELLED = "(unlabelled)"


class Outcome(StrEnum):
    """What became of one mime."""

    HIT = "hit"
    WRONG = "wrong"
    MISSED = "missed"


@dataclass(frozen=True)
class Emission:
    """A decision changing to ``behaviour`` at ``time`` (seconds, the recording's clock)."""

    time: float
    behaviour: str

    @property
    def moves(self) -> bool:
        return self.behaviour in MOTION_BEHAVIOURS


@dataclass(frozen=True)
class MatchWindow:
    """How far before the stroke start and after the stroke end a command still counts."""

    before: float = 0.0
    after: float = 1.0

    def bounds(self, mime: MimeTruth) -> tuple[float, float]:
        return mime.start - self.before, mime.end + self.after


@dataclass(frozen=True)
class MimeResult:
    """One mime's outcome, the emission that decided it, and extras emitted around it."""

    truth: MimeTruth
    outcome: Outcome
    emission: Emission | None = None
    extras: tuple[Emission, ...] = ()

    @property
    def latency(self) -> float | None:
        """Hit time minus stroke end (seconds), ``None`` unless a hit."""
        if self.outcome is not Outcome.HIT or self.emission is None:
            return None
        return self.emission.time - self.truth.end


@dataclass(frozen=True)
class FalseCommand:
    emission: Emission
    span: str


@dataclass(frozen=True)
class RecordingScore:
    """The score of one recording.

    ``exposure`` is the seconds of non-mime motion the false-command rates divide by.
    """

    mimes: tuple[MimeResult, ...]
    false_commands: tuple[FalseCommand, ...]
    exposure: float
    span_seconds: dict[str, float] = field(default_factory=dict)
    """Seconds of each non-mime span label (to read false commands per kind of motion)."""


def score_recording(
    emissions: Iterable[Emission | tuple[float, str]],
    mimes: Sequence[MimeTruth] = (),
    non_mimes: Sequence[NonMimeSpan] = (),
    *,
    exposure: float | None = None,
    window: MatchWindow | None = None,
) -> RecordingScore:
    """Match one recording's emissions to its ground truth (module docstring).

    Parameters
    ----------
    emissions : iterable of Emission or (time, behaviour)
        Every change to a behaviour (never to ``no_gesture``), any order.
    mimes : sequence of MimeTruth
    non_mimes : sequence of NonMimeSpan
    exposure : float, optional
        Seconds of non-mime motion observed; default the spans' total duration (real data
        passes its tracked time, which leaves out long tracking gaps).
    window : MatchWindow, optional
    """
    window = window or MatchWindow()
    pending = sorted(
        (e if isinstance(e, Emission) else Emission(float(e[0]), str(e[1])) for e in emissions),
        key=lambda e: e.time,
    )
    used = [False] * len(pending)
    results: list[MimeResult] = []
    for mime in sorted(mimes, key=lambda m: m.start):
        low, high = window.bounds(mime)
        inside = [i for i, e in enumerate(pending) if not used[i] and low <= e.time <= high]
        right = [i for i in inside if pending[i].behaviour == mime.behaviour]
        if right:
            chosen, outcome = right[0], Outcome.HIT
        elif inside:
            chosen, outcome = inside[0], Outcome.WRONG
        else:
            results.append(MimeResult(mime, Outcome.MISSED))
            continue
        used[chosen] = True
        results.append(MimeResult(mime, outcome, pending[chosen]))
    extras: dict[int, list[Emission]] = {}
    false_commands: list[FalseCommand] = []
    for i, emission in enumerate(pending):
        if used[i]:
            continue
        owner = next(
            (
                k
                for k, result in enumerate(results)
                if result.truth.episode_start
                <= emission.time
                <= max(result.truth.episode_end, window.bounds(result.truth)[1])
            ),
            None,
        )
        if owner is not None:
            extras.setdefault(owner, []).append(emission)
            continue
        span = next((s.label for s in non_mimes if s.start <= emission.time <= s.end), UNLABELLED)
        false_commands.append(FalseCommand(emission, span))
    results = [
        MimeResult(r.truth, r.outcome, r.emission, tuple(extras.get(k, ()))) if k in extras else r
        for k, r in enumerate(results)
    ]
    if exposure is None:
        exposure = sum(s.duration for s in non_mimes)
    span_seconds: dict[str, float] = {}
    for non_mime in non_mimes:
        span_seconds[non_mime.label] = span_seconds.get(non_mime.label, 0.0) + non_mime.duration
    return RecordingScore(tuple(results), tuple(false_commands), float(exposure), span_seconds)


@dataclass(frozen=True)
class Summary:
    """Totals over recordings: the numbers a table row shows."""

    mimes: int = 0
    hits: int = 0
    wrong: int = 0
    missed: int = 0
    latencies: tuple[float, ...] = ()
    extra_motion: int = 0
    extra_hover: int = 0
    false_motion: int = 0
    false_hover: int = 0
    exposure: float = 0.0
    recordings: int = 0
    stroke_seconds: dict[str, tuple[float, ...]] = field(default_factory=dict)
    """Outcome -> the stroke durations of its mimes (are the misses the short strokes?)."""
    per_behaviour: dict[str, tuple[int, int]] = field(default_factory=dict)
    false_by_span: dict[str, dict[str, int]] = field(default_factory=dict)
    """Span label -> behaviour -> false commands, labels with most commands first."""
    span_seconds: dict[str, float] = field(default_factory=dict)

    @classmethod
    def of(cls, scores: Iterable[RecordingScore]) -> Summary:
        outcomes: Counter[Outcome] = Counter()
        latencies: list[float] = []
        extra: Counter[bool] = Counter()
        false: Counter[bool] = Counter()
        by_span: dict[str, Counter[str]] = {}
        span_seconds: dict[str, float] = {}
        per: dict[str, list[int]] = {}
        strokes: dict[str, list[float]] = {}
        exposure = 0.0
        recordings = 0
        for score in scores:
            recordings += 1
            exposure += score.exposure
            for result in score.mimes:
                outcomes[result.outcome] += 1
                strokes.setdefault(result.outcome.value, []).append(
                    result.truth.end - result.truth.start
                )
                tally = per.setdefault(result.truth.behaviour, [0, 0])
                tally[0] += result.outcome is Outcome.HIT
                tally[1] += 1
                if result.latency is not None:
                    latencies.append(result.latency)
                extra.update(e.moves for e in result.extras)
            false.update(f.emission.moves for f in score.false_commands)
            for command in score.false_commands:
                by_span.setdefault(command.span, Counter())[command.emission.behaviour] += 1
            for label, seconds in score.span_seconds.items():
                span_seconds[label] = span_seconds.get(label, 0.0) + seconds
        return cls(
            mimes=sum(outcomes.values()),
            hits=outcomes[Outcome.HIT],
            wrong=outcomes[Outcome.WRONG],
            missed=outcomes[Outcome.MISSED],
            latencies=tuple(latencies),
            extra_motion=extra[True],
            extra_hover=extra[False],
            false_motion=false[True],
            false_hover=false[False],
            exposure=exposure,
            recordings=recordings,
            stroke_seconds={k: tuple(v) for k, v in strokes.items()},
            per_behaviour={b: (hit, n) for b, (hit, n) in sorted(per.items())},
            false_by_span={
                span: dict(counts.most_common())
                for span, counts in sorted(by_span.items(), key=lambda kv: -kv[1].total())
            },
            span_seconds=span_seconds,
        )

    @property
    def recall(self) -> float:
        return self.hits / self.mimes if self.mimes else float("nan")

    @property
    def median_latency(self) -> float:
        return statistics.median(self.latencies) if self.latencies else float("nan")

    @property
    def hours(self) -> float:
        return self.exposure / 3600.0

    @property
    def false_motion_per_hour(self) -> float:
        return self.false_motion / self.hours if self.exposure > 0 else float("nan")

    @property
    def false_hover_per_hour(self) -> float:
        return self.false_hover / self.hours if self.exposure > 0 else float("nan")

    def recall_interval(self, confidence: float = 0.95) -> tuple[float, float]:
        """Wilson score interval of the recall."""
        if not self.mimes:
            return float("nan"), float("nan")
        interval = stats.binomtest(self.hits, self.mimes).proportion_ci(confidence, "wilson")
        return float(interval.low), float(interval.high)

    def rate_upper(self, count: int, confidence: float = 0.95) -> float:
        """Upper end of the two-sided exact Poisson interval of ``count`` events per hour of
        exposure: a rate measured on minutes of data is known only loosely."""
        if self.exposure <= 0:
            return float("nan")
        upper = 0.5 * stats.chi2.ppf(1 - (1 - confidence) / 2, 2 * (count + 1))
        return float(upper / self.hours)
