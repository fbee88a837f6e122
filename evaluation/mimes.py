"""``python -m evaluation.mimes``: mimes recognised and false commands, by source and part.

Producing decisions and scoring them are apart: by default the deployed path produces them
(:func:`evaluation.service_path.service_producer`: frames encoded as a tracker sends them,
through the service's hub and safety gate, the intents it gives); ``--path offline`` runs
the offline stream instead (:func:`offline_emissions`, every change of decision to a
behaviour). :func:`evaluate` scores any producer's emissions with
:func:`~evaluation.scoring.score_recording`.

Sources (parts and seeds fixed in :mod:`evaluation.splits`; ground truth in
:mod:`evaluation.cases`)
* positives: the people generator's mime sessions (40 seeds a part, 5 mimes each), MSR
  Action3D a09 circles, LabanotationSuite ``Ges04_comehere`` (test), our scripted person
  (``scripted_session`` seeds 0-19, which the gates were tuned on);
* negatives: MSRC-12, UTKinect, MSR Action3D actions other than a09, the generator's everyday
  sessions (40 seeds a part, 60 s each), the other LabanotationSuite takes (test).

For every missed or wrong mime the details say which no-gesture reason the stream's windows
gave most often, over the windows that see at least half a window of its stroke.

Run ``python -m evaluation.mimes [--quick] [--path service|offline] [--json FILE]``;
``--quick`` takes 10 generator seeds a part and every fourth MSRC-12 file. Seeded throughout:
the same command gives the same table.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import time
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from recogniser.model import BehaviourModel
from recogniser.pipeline import RecogniserConfig
from recogniser.streaming import run_stream
from recogniser.track import JointTrack
from recogniser.types import NO_GESTURE, Decision, Reason

from . import cases
from .scoring import Emission, MatchWindow, Outcome, RecordingScore, Summary, score_recording
from .splits import TEST_SEEDS, TUNING_SEEDS, Part

COMMAND = "python -m evaluation.mimes"
CLASSIFIED = "(classified)"
"""The reason shown for a window that passed every gate (its leader is then the question)."""

Producer = Callable[[JointTrack], tuple[list[Emission], list[Decision]]]
"""Track -> its emissions and (for diagnosis, may be empty) the stream's decisions."""


@dataclass(frozen=True)
class Source:
    """A named group of cases: one row of the table."""

    name: str
    part: str
    data: str
    cases: Callable[[], Iterable[cases.Case]]


@dataclass
class Result:
    source: Source
    summary: Summary
    why_missed: Counter[str] = field(default_factory=Counter)
    seconds: float = 0.0
    by_group: dict[str, Summary] = field(default_factory=dict)
    """The summary per case group (the generator's tracker joint sets), if there are groups."""


def shared_data() -> Path:
    """``$PANTOMIME_SHARED_DATA``, else ``../shared/data`` beside the repository."""
    default = Path(__file__).resolve().parent.parent.parent / "shared" / "data"
    return Path(os.environ.get("PANTOMIME_SHARED_DATA", default))


def sources(data: Path, quick: bool = False) -> list[Source]:
    """Every row of the evaluation, tuning parts before test parts."""
    n = 10 if quick else 40
    every = 4 if quick else 1
    rows: list[Source] = []
    for part in (Part.TUNING, Part.TEST):
        seeds = TUNING_SEEDS if part is Part.TUNING else TEST_SEEDS
        span = f"seeds {seeds.start}-{seeds.start + n - 1}"
        msr = "s01-s02" if part is Part.TUNING else "s03-s05"
        msrc_subjects = "p01-p15" if part is Part.TUNING else "p16-p30"
        utk = "s01-s05" if part is Part.TUNING else "s06-s10"

        def people(part=part):
            return cases.generated_mimes(part, n)

        def everyday(part=part):
            return cases.generated_everyday(part, n)

        def circles(part=part):
            return cases.msr_action3d(data, part, circles=True)

        def msr_other(part=part):
            return cases.msr_action3d(data, part, circles=False)

        def msrc(part=part):
            return cases.msrc12(data, part, every)

        def utkinect(part=part):
            return cases.utkinect(data, part)

        rows += [
            Source("people mimes", part.value, f"mime_session {span}", people),
            *_flight_and_shape_rows(part, n),
            Source("MSR Action3D a09 circles", part.value, f"subjects {msr}", circles),
            Source("people everyday", part.value, f"everyday_session {span}, 60 s", everyday),
            Source("MSR Action3D other actions", part.value, f"subjects {msr}", msr_other),
            Source(
                "MSRC-12",
                part.value,
                f"subjects {msrc_subjects}" + (", every 4th file" if quick else ""),
                msrc,
            ),
            Source("UTKinect", part.value, f"subjects {utk}", utkinect),
        ]
    rows += [
        Source(
            "Labanotation Ges04 comehere",
            Part.TEST.value,
            "one take",
            lambda: cases.labanotation(data, comehere=True),
        ),
        Source(
            "Labanotation other takes",
            Part.TEST.value,
            "5 takes",
            lambda: cases.labanotation(data, comehere=False),
        ),
        Source(
            "scripted person (ours)",
            Part.TUNING.value,
            "scripted_session seeds 0-19",
            lambda: cases.scripted(range(10 if quick else 20)),
        ),
        *independent_rows(n),
    ]
    return rows


def _flight_and_shape_rows(part: Part, n: int) -> list[Source]:
    """Test part only: flight-mimes and drawn shapes of seeds no fit or choice saw (their
    tuning seeds are the rejection's fit and curve data, :mod:`evaluation.fit_rejection`)."""
    if part is not Part.TEST:
        return []
    span = f"seeds {TEST_SEEDS.start}-{TEST_SEEDS.start + n - 1}"

    def flights():
        from .fit_rejection import traced_library

        return cases.flight_mimes(TEST_SEEDS[:n], traced_library(), Part.TEST)

    return [
        Source("flight-mimes", part.value, f"flight_session {span}", flights),
        Source(
            "drawn shapes",
            part.value,
            f"shapes_session {span}",
            lambda: cases.drawn_shapes(TEST_SEEDS[:n], Part.TEST),
        ),
    ]


INDEPENDENT = "independent"
"""Row names of the independent generator's sources start with this."""


def independent_rows(n: int) -> list[Source]:
    """The independent people generator (:mod:`evaluation.independent`; test only): its mimes,
    everyday motion and drawn shapes, and a hand tracing the drone's own orbits and summons
    as our simulator flies them (``pantomime sim record``'s flights, seed 7)."""

    def traced(behaviour: str):
        from sim.record import record_behaviours

        flights = record_behaviours(10, seed=7, behaviours=(behaviour,))
        return cases.independent("traced", 10, flights)

    return [
        Source(
            f"{INDEPENDENT} mimes",
            Part.TEST.value,
            f"mime_session seeds 0-{n - 1}",
            lambda: cases.independent("mimes", n),
        ),
        Source(
            f"{INDEPENDENT} everyday",
            Part.TEST.value,
            f"everyday_session seeds 0-{n - 1}",
            lambda: cases.independent("everyday", n),
        ),
        Source(
            f"{INDEPENDENT} shapes",
            Part.TEST.value,
            f"shapes_session seeds 0-{n - 1}",
            lambda: cases.independent("shapes", n),
        ),
        Source(
            f"{INDEPENDENT} traced orbits",
            Part.TEST.value,
            "traced_session seeds 0-9, sim circles (seed 7)",
            lambda: traced("circle"),
        ),
        Source(
            f"{INDEPENDENT} traced summons",
            Part.TEST.value,
            "traced_session seeds 0-9, sim summons (seed 7)",
            lambda: traced("summon"),
        ),
    ]


def offline_emissions(model: BehaviourModel, config: RecogniserConfig) -> Producer:
    """The offline stream as a producer: every change of decision to a behaviour."""

    def produce(track: JointTrack) -> tuple[list[Emission], list[Decision]]:
        decisions, _ = run_stream(track, model, config)
        emissions = [
            Emission(d.time, d.behaviour)
            for d in decisions
            if d.changed and d.behaviour != NO_GESTURE
        ]
        return emissions, decisions

    return produce


def why_missed(
    score: RecordingScore, decisions: Sequence[Decision], window: MatchWindow
) -> Counter[str]:
    """For each missed or wrong mime, the reason its windows gave most often.

    The windows asked are those ending from half a window after the stroke start to the end
    of the matching window: each sees at least half a window of stroke (or all of a short one),
    not just the preparation before it.
    """
    reasons: Counter[str] = Counter()
    for result in score.mimes:
        if result.outcome is Outcome.HIT:
            continue
        _, high = window.bounds(result.truth)
        low = min(result.truth.start + 0.5 * _window_seconds(decisions), high)
        seen = Counter(
            d.reason.value if d.reason is not Reason.CLASSIFIED else f"{CLASSIFIED} {d.candidate}"
            for d in decisions
            if low <= d.time <= high
        )
        tag = "missed" if result.outcome is Outcome.MISSED else "wrong"
        reason = seen.most_common(1)[0][0] if seen else "no window"
        reasons[f"{result.truth.behaviour} {tag}: {reason}"] += 1
    return reasons


def _window_seconds(decisions: Sequence[Decision]) -> float:
    if not decisions:
        return 0.0
    return decisions[0].window_end - decisions[0].window_start


def evaluate(source: Source, produce: Producer, window: MatchWindow | None = None) -> Result:
    """Score every case of a source with the emissions ``produce`` gives."""
    window = window or MatchWindow()
    started = time.perf_counter()
    scores, reasons = [], Counter[str]()
    groups: dict[str, list[RecordingScore]] = {}
    for case in source.cases():
        emissions, decisions = produce(case.track)
        score = score_recording(
            emissions, case.mimes, case.non_mimes, exposure=case.exposure, window=window
        )
        scores.append(score)
        groups.setdefault(case.group, []).append(score)
        reasons += why_missed(score, decisions, window)
    by_group = {g: Summary.of(s) for g, s in sorted(groups.items())} if len(groups) > 1 else {}
    return Result(source, Summary.of(scores), reasons, time.perf_counter() - started, by_group)


def _number(value: float, digits: int = 1) -> str:
    return "-" if value is None or math.isnan(value) else f"{value:.{digits}f}"


def table(results: Sequence[Result]) -> str:
    """The results as a markdown table."""
    lines = [
        "| source | part | data | recordings | recognised (%, 95 % CI) | wrong | missed "
        "| median latency (s) | extras around mimes (motion/hover) | non-mime min "
        "| false motion /h (count; 95 % upper) | false hover /h (count; 95 % upper) |",
        "|" + "---|" * 12,
    ]
    for r in results:
        s = r.summary
        if s.mimes:
            low, high = s.recall_interval()
            recognised = (
                f"{s.hits}/{s.mimes} ({100 * s.recall:.1f} %, {100 * low:.0f}-{100 * high:.0f})"
            )
            positives = [recognised, str(s.wrong), str(s.missed), _number(s.median_latency, 2)]
            extras = f"{s.extra_motion}/{s.extra_hover}"
        else:
            positives, extras = ["", "", "", ""], ""
        if s.exposure > 0:
            negatives = [
                _number(s.exposure / 60.0),
                f"{_number(s.false_motion_per_hour)} ({s.false_motion}; "
                f"<= {_number(s.rate_upper(s.false_motion))})",
                f"{_number(s.false_hover_per_hour)} ({s.false_hover}; "
                f"<= {_number(s.rate_upper(s.false_hover))})",
            ]
        else:
            negatives = ["", "", ""]
        cells = [r.source.name, r.source.part, r.source.data, str(s.recordings)]
        lines.append("| " + " | ".join([*cells, *positives, extras, *negatives]) + " |")
    return "\n".join(lines)


def details(results: Sequence[Result]) -> str:
    """Per source: recall per behaviour, why mimes were missed, what the false commands were."""
    lines = []
    for r in results:
        s = r.summary
        parts = []
        if s.per_behaviour:
            parts.append(
                "recognised "
                + ", ".join(f"{b} {hit}/{n}" for b, (hit, n) in s.per_behaviour.items())
            )
        if len(s.stroke_seconds) > 1:
            parts.append(
                "median stroke "
                + ", ".join(
                    f"{outcome} {statistics.median(seconds):.2f} s"
                    for outcome, seconds in sorted(s.stroke_seconds.items())
                )
            )
        if r.by_group:
            parts.append(
                "by tracker joint set "
                + ", ".join(_group(name, group) for name, group in r.by_group.items())
            )
        if r.why_missed:
            parts.append(
                "not recognised because "
                + ", ".join(f"{k} {v}" for k, v in r.why_missed.most_common())
            )
        if s.false_by_span:
            shown = []
            for span, counts in list(s.false_by_span.items())[:8]:
                minutes = s.span_seconds.get(span, 0.0) / 60.0
                which = ", ".join(f"{b} {n}" for b, n in counts.items())
                shown.append(f"{span} ({minutes:.1f} min): {which}")
            parts.append("false commands in " + "; ".join(shown))
        if parts:
            lines.append(f"* **{r.source.name}, {r.source.part}**: " + "; ".join(parts) + ".")
    return "\n".join(lines)


def _group(name: str, summary: Summary) -> str:
    if summary.mimes:
        return f"{name} {summary.hits}/{summary.mimes}"
    return (
        f"{name} {summary.false_motion} motion + {summary.false_hover} hover "
        f"in {summary.exposure / 60.0:.1f} min"
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="10 seeds a part, 1/4 of MSRC-12")
    parser.add_argument("--json", type=Path, help="also write every number to this file")
    parser.add_argument("--only", nargs="*", help="sources whose name contains one of these")
    parser.add_argument(
        "--path",
        choices=("service", "offline"),
        default="service",
        help="through the service's hub and gate (default), or the offline stream",
    )
    args = parser.parse_args(argv)
    from service.library import train

    from .service_path import service_producer

    data = shared_data()
    if not data.is_dir():
        print(
            f"evaluation.mimes: no shared data at {data} (set PANTOMIME_SHARED_DATA)",
            file=sys.stderr,
        )
        return 2
    model, config = train()
    if args.path == "service":
        produce = service_producer(model, config)
    else:
        produce = offline_emissions(model, config)
    results = []
    for source in sources(data, args.quick):
        if args.only and not any(word.lower() in source.name.lower() for word in args.only):
            continue
        result = evaluate(source, produce)
        print(f"{source.name}, {source.part}: {result.seconds:.0f} s", file=sys.stderr, flush=True)
        results.append(result)
    command = (
        COMMAND
        + (" --quick" if args.quick else "")
        + (" --path offline" if args.path == "offline" else "")
    )
    how = (
        "through the service's hub and safety gate (default settings, the stand-in drone)"
        if args.path == "service"
        else "the offline stream"
    )
    print(f"`{command}` (recogniser: service.library.train(), default RecogniserConfig; {how})\n")
    print(table(results))
    print()
    print(details(results))
    if args.json:
        args.json.write_text(json.dumps([_as_dict(r) for r in results], indent=2))
    return 0


def _as_dict(result: Result) -> dict:
    s = result.summary
    return {
        "source": result.source.name,
        "part": result.source.part,
        "data": result.source.data,
        "recordings": s.recordings,
        "mimes": s.mimes,
        "hits": s.hits,
        "wrong": s.wrong,
        "missed": s.missed,
        "median_latency_s": s.median_latency,
        "extra_motion": s.extra_motion,
        "extra_hover": s.extra_hover,
        "non_mime_minutes": s.exposure / 60.0,
        "false_motion": s.false_motion,
        "false_hover": s.false_hover,
        "false_motion_per_hour": s.false_motion_per_hour,
        "false_hover_per_hour": s.false_hover_per_hour,
        "per_behaviour": s.per_behaviour,
        "false_by_span": s.false_by_span,
        "why_missed": dict(result.why_missed),
    }


if __name__ == "__main__":
    raise SystemExit(main())
