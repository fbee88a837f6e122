"""``python -m evaluation.census [--part test] [--count 40]``: what the people generator's
mime sessions of a part hold (people, trackers, strokes), so that claims about the
generator's variety are reproducible."""

from __future__ import annotations

import argparse
from collections import Counter
from collections.abc import Iterable, Sequence

import numpy as np

from recogniser.types import HOVER

from .people import Session, mime_session
from .splits import Part, seeds


def _count(items: Iterable[str]) -> str:
    return ", ".join(f"{k} {n}" for k, n in Counter(items).most_common())


def describe(sessions: Sequence[Session]) -> str:
    """A few lines on the sessions: people, trackers, circles, summons, strokes and holds."""
    mimes = [m for s in sessions for m in s.mimes]
    strokes = [m for m in mimes if m.behaviour != HOVER]
    circles = [m.detail["plane"] for m in mimes if m.behaviour == "circle"]
    summons = [f"{m.detail['style']} {m.detail['end']}" for m in mimes if m.behaviour == "summon"]
    durations = np.array([m.end - m.start for m in mimes])
    heights = [s.person.body.height for s in sessions]
    rates = [s.tracker.rate for s in sessions]
    minutes = sum(s.track.duration for s in sessions) / 60
    return "\n".join(
        [
            f"{len(sessions)} sessions, {minutes:.1f} min, {len(mimes)} mimes "
            f"({_count(m.behaviour for m in mimes)})",
            f"left-handed {sum(s.person.side == 'left' for s in sessions)}, "
            f"children (under 1.5 m) {sum(h < 1.5 for h in heights)}, "
            f"heights {min(heights):.2f}-{max(heights):.2f} m",
            f"joint sets {_count(s.tracker.joint_set for s in sessions)}",
            f"frame rates {min(rates):.1f}-{max(rates):.1f} Hz",
            f"circle planes {_count(circles)}",
            f"summons {_count(summons)}",
            f"strokes {durations.min():.2f}-{durations.max():.2f} s "
            f"(median {np.median(durations):.2f}); no hold before "
            f"{sum(m.detail['hold_before'] == 0 for m in strokes)} of {len(strokes)}, none after "
            f"{sum(m.detail['hold_after'] == 0 for m in strokes)} (hovers have none)",
        ]
    )


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--part", choices=[p.value for p in Part], default=Part.TEST.value)
    parser.add_argument("--count", type=int, default=40)
    args = parser.parse_args(argv)
    chosen = seeds(Part(args.part), args.count)
    print(f"mime_session seeds {chosen.start}-{chosen.stop - 1} ({args.part})")
    print(describe([mime_session(seed) for seed in chosen]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
