"""``pantomime reproduce``: the thesis's chapter-2 tables and figure 2.3 (see evaluation)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from evaluation import reports
from evaluation.reproduce import reproduce

EXAMPLE = "pantomime reproduce"


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--tables",
        default="2.1,2.2,2.3,2.4",
        help="comma-separated tables to run (2.1 and 2.2 need --auslan / --characters)",
    )
    parser.add_argument("--auslan", help="Auslan data: a .ts file or a folder of .ts files")
    parser.add_argument("--characters", help="character trajectories: .ts file or folder")
    parser.add_argument("--repeats", type=int, default=10, help="k-fold repeats")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--flights", type=int, default=100, help="quadrotor flights per class")
    parser.add_argument("--vowel-length", type=int, default=20)
    parser.add_argument("--no-figure", action="store_true", help="skip figure 2.3")
    parser.add_argument("--no-dtw", action="store_true", help="skip the DTW-1NN rows")
    parser.add_argument("--out", default="out/reproduce", help="folder for JSON and PNG")
    parser.add_argument(
        "--quick", action="store_true", help="table 2.4 only, 2 repeats, 40 flights per class"
    )
    parser.add_argument("--no-progress", action="store_true")


def run(args: argparse.Namespace) -> int:
    try:
        report, text = reproduce(args)
    except (ValueError, OSError) as error:
        print(f"pantomime reproduce: {error}", file=sys.stderr)
        return 2
    print(text)
    out = Path(args.out)
    reports.write_json(out / "reproduce.json", report)
    print(f"\nwrote {out / 'reproduce.json'}")
    return 0
