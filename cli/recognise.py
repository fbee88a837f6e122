"""``pantomime recognise FILE_OR_FOLDER``: the behaviour chosen over time in recorded gestures.

Each recording is streamed frame by frame through the same decision maker the service runs,
and every change of behaviour is printed with its time and probability. Recordings of
joints that the stream cannot use (no hand) are reported and skipped.
"""

from __future__ import annotations

import argparse
import sys

from recogniser.streaming import run_stream
from recogniser.track import RecordingError
from recogniser.types import NO_GESTURE
from service.library import SYNTHETIC, train

EXAMPLE = "pantomime recognise ../shared/data/MSRC12/P1_1_1_p19.csv"


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("path", help="a recording folder, a recording CSV, or a dataset file")
    parser.add_argument(
        "--library", default=SYNTHETIC, help="behaviour library: 'synthetic' or a recording folder"
    )
    parser.add_argument("--all", action="store_true", help="print every window, not only changes")
    parser.add_argument("--seed", type=int, default=0, help="seed of the synthetic library")


def run(args: argparse.Namespace) -> int:
    from tracker.load import load_any

    try:
        tracks = load_any(args.path)
        model, config = train(args.library, seed=args.seed)
    except (RecordingError, FileNotFoundError, ValueError) as error:
        print(f"pantomime recognise: {error}", file=sys.stderr)
        return 2
    if not tracks:
        print(f"pantomime recognise: no recordings found in {args.path}", file=sys.stderr)
        return 2
    for track in tracks:
        name = track.source or "recording"
        truth = f" (labelled {track.label})" if track.label else ""
        print(f"== {name}{truth}: {track.n_frames} frames, {track.duration:.1f} s")
        if not any(track.has_joint(j) for j in config.candidates):
            print(f"   skipped: none of {', '.join(config.candidates)} is in this recording")
            continue
        decisions, stream = run_stream(track, model, config)
        start = track.times[0]
        for decision in decisions:
            if args.all or decision.changed:
                note = f"  [{decision.reason}]" if decision.reason and args.all else ""
                print(
                    f"   {decision.time - start:7.2f} s  {decision.behaviour:<10} "
                    f"p={decision.confidence:.2f}{note}"
                )
        emitted = [d.behaviour for d in decisions if d.changed and d.behaviour != NO_GESTURE]
        print(
            f"   behaviours: {', '.join(emitted) if emitted else 'none'}"
            f"  ({stream.stats.windows} windows, {stream.stats.rejected_frames} frames rejected)"
        )
    return 0
