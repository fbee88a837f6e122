"""``python -m evaluation.enrolment``: mimes commanded with and without enrolment, on held-out
takes of the same generated people (issue 16, item 5; enrolment is optional for the user).

For each person (the people generator's test seeds 10000-10019, so nothing here was tuned
on): one session in which they mime each behaviour once is their enrolment; its strokes
(with 0.3 s either side) are the takes (:mod:`recogniser.enrolment`, two examples a take).
Two more sessions of the **same person** (same body, hand and place; the session seeds
plus 500 and 1000) are the held-out takes. Both are scored through the service's path
(:mod:`evaluation.service_path`), with the library alone and with the library plus that
person's examples; the table gives mimes commanded per behaviour, wrong behaviours, and the
false commands in the everyday motion between the mimes.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from recogniser.enrolment import Take, enrol, with_examples

from . import people
from .scoring import Summary, score_recording
from .service_path import run_service
from .splits import TEST_SEEDS

COMMAND = "python -m evaluation.enrolment"
HELD_OUT = (500, 1000)
MARGIN = 0.3


def measure(count: int = 20) -> dict[str, Summary]:
    """Summaries ``{"without": ..., "with": ...}`` over ``count`` people's held-out takes."""
    from service.library import train

    model, config = train()
    scores: dict[str, list] = {"without": [], "with": []}
    for seed in TEST_SEEDS[:count]:
        enrolment = people.mime_session(seed)
        takes = [Take(m.behaviour, m.start - MARGIN, m.end + MARGIN) for m in enrolment.mimes]
        mine = with_examples(model, enrol(model, config, enrolment.track, takes))
        for offset in HELD_OUT:
            held_out = people.mime_session(seed + offset, person=enrolment.person)
            for name, used in (("without", model), ("with", mine)):
                run = run_service(held_out.track, used, config)
                scores[name].append(
                    score_recording(run.emissions, held_out.mimes, held_out.non_mimes)
                )
        print(f"person {seed} done", file=sys.stderr, flush=True)
    return {name: Summary.of(s) for name, s in scores.items()}


def table(summaries: dict[str, Summary]) -> str:
    behaviours = sorted(next(iter(summaries.values())).per_behaviour)
    lines = [
        "| library | mimes commanded | " + " | ".join(behaviours) + " | wrong | false motion "
        "/ hover per hour (count) |",
        "|" + "---|" * (len(behaviours) + 4),
    ]
    for name, s in summaries.items():
        cells = [f"{h}/{n}" for h, n in (s.per_behaviour[b] for b in behaviours)]
        lines.append(
            f"| {name} enrolment | {s.hits}/{s.mimes} ({100 * s.recall:.1f} %) | "
            + " | ".join(cells)
            + f" | {s.wrong} | {s.false_motion_per_hour:.1f} / {s.false_hover_per_hour:.1f} "
            f"({s.false_motion} / {s.false_hover}) |"
        )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--people", type=int, default=20)
    args = parser.parse_args(argv)
    print(f"`{COMMAND}` ({args.people} people, 2 held-out sessions each)\n")
    print(table(measure(args.people)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
