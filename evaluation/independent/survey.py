"""What the generator draws, over many seeds: ``python -m evaluation.independent.survey``.

Builds ``--sessions`` mime sessions (seeds 0..N-1), a third as many shapes sessions and a
third as many 30 s everyday sessions, and prints the spread of what they hold: session
lengths, stroke durations per behaviour, joint sets, frame rates, trackers, the share of
mimes by the dominant hand and of children, lost joint-frames, circle planes, summon
variants, everyday labels, and how the circle test (:func:`.paths.is_closed_circle`, on the
exact motion) judges every mimed circle and every drawn shape.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter, defaultdict

import numpy as np

from .compose import build_everyday, build_mimes, build_shapes
from .paths import is_closed_circle


def _stroke(built, hand: str, start: float, end: float) -> np.ndarray:
    return built.motion.between(start, end).joint(hand)


def survey(sessions: int) -> list[str]:
    began = time.perf_counter()
    strokes: dict[str, list[float]] = defaultdict(list)
    sets: Counter[str] = Counter()
    rates: Counter[int] = Counter()
    trackers: Counter[str] = Counter()
    planes: Counter[str] = Counter()
    variants: Counter[str] = Counter()
    labels: Counter[str] = Counter()
    lengths: list[float] = []
    lost: list[float] = []
    dominant: list[bool] = []
    children = circles_missed = circles = 0
    for seed in range(sessions):
        built = build_mimes(seed)
        session = built.session
        lengths.append(session.track.duration)
        sets[session.joint_set] += 1
        rates[int(session.mimes[0].detail["frame_rate"])] += 1
        trackers[session.mimes[0].detail["tracker"]] += 1
        children += bool(session.mimes[0].detail["child"])
        lost.append(float(np.isnan(session.track.positions[..., 0]).mean()))
        labels.update(span.label for span in session.non_mimes)
        for mime in session.mimes:
            strokes[mime.behaviour].append(mime.end - mime.start)
            dominant.append(bool(mime.detail["dominant_hand"]))
            if mime.behaviour == "circle":
                planes[mime.detail["plane"]] += 1
                circles += 1
                circles_missed += not is_closed_circle(
                    _stroke(built, mime.hand, mime.start, mime.end)
                )
            if mime.behaviour == "summon":
                variants[mime.detail["variant"]] += 1
    shapes, shapes_flagged = 0, 0
    for seed in range(sessions // 3):
        built = build_shapes(seed)
        for act in built.acts:
            if act.stroke_start is not None and act.stroke_end is not None:
                shapes += 1
                shapes_flagged += is_closed_circle(
                    _stroke(built, act.hand, act.stroke_start, act.stroke_end)
                )
    for seed in range(sessions // 3):
        labels.update(span.label for span in build_everyday(seed, 30.0).session.non_mimes)
    lines = [
        f"{sessions} mime sessions, {sessions // 3} shapes, {sessions // 3} everyday (30 s): "
        f"{time.perf_counter() - began:.1f} s",
        f"session length: median {np.median(lengths):.1f} s, "
        f"{min(lengths):.1f}-{max(lengths):.1f} s",
    ]
    for behaviour, seconds in sorted(strokes.items()):
        lines.append(
            f"  {behaviour:9s} stroke: median {np.median(seconds):.2f} s, "
            f"{min(seconds):.2f}-{max(seconds):.2f} s"
        )
    lines += [
        f"joint sets {dict(sets)}",
        f"nominal frame rates {dict(sorted(rates.items()))}",
        f"trackers {dict(trackers)}",
        f"mimes by the dominant hand {100 * np.mean(dominant):.1f} %, "
        f"children {100 * children / sessions:.1f} %",
        f"lost joint-frames: median {np.median(lost):.3f}, max {max(lost):.3f}",
        f"circle planes {dict(planes)}; summons {dict(variants)}",
        f"circle test: mimed circles missed {circles_missed} of {circles}, "
        f"shapes taken for circles {shapes_flagged} of {shapes}",
        f"non-mime spans {dict(labels.most_common())}",
    ]
    return lines


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sessions", type=int, default=300, help="mime sessions (default 300)")
    args = parser.parse_args(argv)
    print("\n".join(survey(args.sessions)))


if __name__ == "__main__":
    main()
