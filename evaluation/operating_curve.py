"""The operating curve: mimes commanded against false commands an hour, as the rejection
threshold sweeps, through the service's path; and the operating point chosen on it.

Each threshold replays the recorded windows (:func:`evaluation.windows.replay`) through the
real stream, hub and gate, so every point is what the deployed service would have commanded
with ``RecogniserConfig.rejection_threshold`` at that value. The point is chosen on the
**tuning** part only (:func:`choose`); a test part's curve is drawn for information and
never consulted.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace

from recogniser.config import RecogniserConfig
from recogniser.model import BehaviourModel
from recogniser.rejection import MimeRejection

from .scoring import RecordingScore, Summary, score_recording
from .windows import Recording, replay

THRESHOLDS: tuple[float, ...] = (
    0.1,
    0.3,
    0.5,
    0.6,
    0.7,
    0.75,
    0.8,
    0.85,
    0.9,
    0.93,
    0.95,
    0.97,
    0.98,
    0.99,
)
GROUPS = ("mimes", "real mimes", "everyday", "real everyday")
"""Generated mimes, real mimes, generated everyday motion, real everyday motion."""


@dataclass(frozen=True)
class Point:
    """One threshold's scores per group (:data:`GROUPS`)."""

    threshold: float
    scores: dict[str, list[RecordingScore]] = field(default_factory=dict)

    def summary(self, group: str) -> Summary:
        return Summary.of(self.scores.get(group, []))

    @property
    def recall(self) -> float:
        """Mimes commanded, generated and real together."""
        mimes = self.summary("mimes")
        real = self.summary("real mimes")
        return (mimes.hits + real.hits) / max(mimes.mimes + real.mimes, 1)


def score(
    recordings: Sequence[Recording],
    model: BehaviourModel,
    config: RecogniserConfig,
    rejection: MimeRejection | None,
) -> list[RecordingScore]:
    """Each recording replayed at ``config``'s threshold and scored."""
    out = []
    for recording in recordings:
        case = recording.case
        run = replay(recording, model, config, rejection)
        out.append(
            score_recording(run.emissions, case.mimes, case.non_mimes, exposure=case.exposure)
        )
    return out


def sweep(
    groups: Mapping[str, Sequence[Recording]],
    model: BehaviourModel,
    config: RecogniserConfig,
    rejection: MimeRejection,
    thresholds: Sequence[float] = THRESHOLDS,
) -> list[Point]:
    """The curve over recordings grouped as :data:`GROUPS`."""
    points = []
    for threshold in thresholds:
        at = replace(config, rejection_threshold=threshold)
        points.append(
            Point(threshold, {g: score(r, model, at, rejection) for g, r in groups.items()})
        )
    return points


def merge(points: Sequence[Point]) -> Point:
    """Points of the same threshold over disjoint recordings (cross-validation folds)."""
    scores: dict[str, list[RecordingScore]] = {}
    for point in points:
        for group, group_scores in point.scores.items():
            scores.setdefault(group, []).extend(group_scores)
    return Point(points[0].threshold, scores)


def choose(
    points: Sequence[Point], motion_per_hour: float, hover_per_hour: float, wrong: float = 0.01
) -> Point:
    """The point with the most mimes commanded (generated and real) whose false motion and
    false hovers an hour of real everyday motion, and whose wrong behaviours (a fraction of
    the mimes), stay within the limits; ties go to the higher threshold. With none within
    them, the one with the fewest false motion commands and wrong behaviours."""

    def wrong_fraction(p: Point) -> float:
        mimes, real = p.summary("mimes"), p.summary("real mimes")
        return (mimes.wrong + real.wrong) / max(mimes.mimes + real.mimes, 1)

    def within(p: Point) -> bool:
        real = p.summary("real everyday")
        return (
            real.false_motion_per_hour <= motion_per_hour
            and real.false_hover_per_hour <= hover_per_hour
            and wrong_fraction(p) <= wrong
        )

    ok = [p for p in points if within(p)]
    if not ok:
        return min(
            points,
            key=lambda p: (
                p.summary("real everyday").false_motion,
                wrong_fraction(p),
                -p.threshold,
            ),
        )
    return max(ok, key=lambda p: (p.recall, p.threshold))


def _rate(summary: Summary, motion: bool) -> str:
    value = summary.false_motion_per_hour if motion else summary.false_hover_per_hour
    count = summary.false_motion if motion else summary.false_hover
    return "-" if math.isnan(value) else f"{value:.1f} ({count})"


def table(points: Sequence[Point], chosen: Point | None = None) -> str:
    """The curve as a markdown table; the chosen point's row is marked."""
    lines = [
        "| threshold | mimes commanded (generated) | real mimes | wrong | median latency (s) "
        "| false motion /h, real | false hover /h, real | false motion /h, generated "
        "| false hover /h, generated |",
        "|" + "---|" * 9,
    ]
    for p in points:
        mimes, real = p.summary("mimes"), p.summary("real mimes")
        real_every, every = p.summary("real everyday"), p.summary("everyday")
        mark = " **(chosen)**" if chosen is not None and p.threshold == chosen.threshold else ""
        latency = mimes.median_latency
        cells = [
            f"{p.threshold:g}{mark}",
            f"{mimes.hits}/{mimes.mimes}",
            f"{real.hits}/{real.mimes}",
            str(mimes.wrong + real.wrong),
            "-" if math.isnan(latency) else f"{latency:.2f}",
            _rate(real_every, True),
            _rate(real_every, False),
            _rate(every, True),
            _rate(every, False),
        ]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)
