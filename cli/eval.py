"""``pantomime eval``: the recogniser on recorded gestures (:mod:`evaluation.gestures`)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from evaluation import reports
from evaluation.gestures import PROTOCOLS, evaluate_command, output_name
from recogniser.pipeline import RecogniserConfig

EXAMPLE = "pantomime eval ../shared/data/MSRC12"


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("path", help="recording folder/file, or an importer's dataset file/folder")
    parser.add_argument("--protocol", choices=PROTOCOLS, default="kfold")
    parser.add_argument("--test", help="holdout: the test recordings (the given split)")
    parser.add_argument(
        "--test-fraction", type=float, default=0.3, help="holdout without --test (stratified)"
    )
    parser.add_argument("--folds", type=int, default=5)
    parser.add_argument("--repeats", type=int, default=10)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--library",
        default="synthetic",
        help="robot-to-human: 'synthetic' or a recording folder of labelled flights",
    )
    parser.add_argument(
        "--library-size", type=int, default=100, help="synthetic flights per behaviour"
    )
    parser.add_argument("--length", type=int, default=RecogniserConfig.length)
    parser.add_argument("--modes", type=int, default=RecogniserConfig.n_modes)
    parser.add_argument("--neighbors", type=int, default=RecogniserConfig.n_neighbors)
    parser.add_argument(
        "--no-compensate", action="store_true", help="plain KNN votes (no bias compensation)"
    )
    parser.add_argument(
        "--min-duration",
        type=float,
        default=None,
        help="shortest usable recording in seconds (default: the stream's min_coverage x window)",
    )
    parser.add_argument(
        "--skip-short", action="store_true", help="drop too-short recordings instead of failing"
    )
    parser.add_argument("--out", help="output folder (default ./out/eval-<name>/)")
    parser.add_argument("--quick", action="store_true", help="reduced run: 2 repeats, 30 flights")
    parser.add_argument("--no-progress", action="store_true")


def run(args: argparse.Namespace) -> int:
    try:
        report, text = evaluate_command(args)
    except (ValueError, OSError) as error:  # RecordingError and EvaluationError included
        print(f"pantomime eval: {error}", file=sys.stderr)
        return 2
    print(text)
    out = Path(args.out) if args.out else Path("out") / f"eval-{output_name(args.path)}"
    result = report["result"]
    reports.write_json(out / "report.json", report)
    reports.save_confusion_png(
        out / "confusion.png", result["labels"], result["confusion"], report["title"]
    )
    print(f"\nwrote {out / 'report.json'} and {out / 'confusion.png'}")
    return 0
