"""``pantomime track train``: build the thesis pose model from MSRC-12 and write it to a file.

Examples::

    pantomime track train --data ../shared/data/MSRC12            # -> the default path
    pantomime track train --data DATA/MSRC12 --out model.npz --seed 1
    pantomime track train --data DATA/MSRC12 --small --subjects p01,p02 --limit 2  # seconds

``--data`` defaults to ``$PANTOMIME_SHARED_DATA/MSRC12``, else ``../shared/data/MSRC12``
beside the repository when it is there. The model is trained on the
training people p01-p15 only (:mod:`tracker.thesis.split`) unless ``--subjects`` says
otherwise, and written where the tracker looks by default
(:func:`tracker.thesis.default_model_path`) unless ``--out`` says otherwise. Errors a user
can fix are one line on stderr, ``pantomime track train: <message>``, exit code 2.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import warnings
from pathlib import Path

EXAMPLE = "pantomime track train --data ../shared/data/MSRC12"
# Where a checkout of the project finds the shared data (``../shared/data`` beside it).
SHARED_BESIDE = Path(__file__).resolve().parents[3] / "shared" / "data" / "MSRC12"


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--data",
        type=Path,
        help="the MSRC-12 folder (default: $PANTOMIME_SHARED_DATA/MSRC12, else "
        "../shared/data/MSRC12 beside the repository)",
    )
    parser.add_argument("--out", type=Path, help="model file (default: the user's cache)")
    parser.add_argument(
        "--subjects", help="comma-separated people to train on (default: p01-p15, the split)"
    )
    parser.add_argument("--limit", type=int, help="at most this many sequences per person")
    parser.add_argument("--seed", type=int, default=0, help="seed of every random choice")
    parser.add_argument(
        "--small", action="store_true", help="a rough model in seconds (for trying things out)"
    )


def run(args: argparse.Namespace) -> int:
    from recogniser.track import RecordingError

    from .model import default_model_path, save_model
    from .split import TRAIN_SUBJECTS
    from .training import TrainingConfig, train_model

    try:
        data = args.data or _default_data()
        if not data.is_dir():
            raise ValueError(f"{data}: no such folder (give the MSRC-12 folder with --data)")
        subjects = tuple(args.subjects.split(",")) if args.subjects else TRAIN_SUBJECTS
        if args.limit is not None and args.limit < 1:
            raise ValueError(f"--limit must be at least 1, got {args.limit}")
        config = TrainingConfig.small() if args.small else TrainingConfig()
        started = time.perf_counter()

        def log(line: str) -> None:
            print(f"[{time.perf_counter() - started:6.1f} s] {line}", flush=True)

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # EM convergence warnings on thin components
            model = train_model(
                data,
                config,
                random_state=args.seed,
                subjects=subjects,
                limit_per_subject=args.limit,
                log=log,
            )
        path = save_model(model, args.out or default_model_path())
    except (RecordingError, ValueError, OSError) as error:
        print(f"pantomime track train: {error}", file=sys.stderr)
        return 2
    print(f"wrote {path}")
    return 0


def _default_data() -> Path:
    shared = os.environ.get("PANTOMIME_SHARED_DATA")
    if shared:
        return Path(shared) / "MSRC12"
    if SHARED_BESIDE.is_dir():
        return SHARED_BESIDE
    raise ValueError("give the MSRC-12 folder with --data (or set PANTOMIME_SHARED_DATA)")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(prog="pantomime track train", description=__doc__)
    configure(parser)
    raise SystemExit(run(parser.parse_args()))
