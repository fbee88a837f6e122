"""``pantomime enrol --user NAME``: a person mimes each behaviour once or twice, and those takes
join the library for that person only (optional; :mod:`recogniser.enrolment`).

Two ways to give the takes:

* **live** (``--connect ENDPOINT``, the default ``tcp/127.0.0.1:7447``): any tracker
  publishing the user's joints (``pantomime track --camera 0 --user NAME``, or ``pantomime
  publish``) is read from Zenoh; the terminal asks for each behaviour in turn ("mime
  take_off ... now") and each take is the ``--take-seconds`` after "now";
* **a recording** (``--recording FILE --takes SPEC``): ``SPEC`` is
  ``behaviour:start-end,...`` in seconds of the recording's clock, e.g.
  ``take_off:2-4.5,hover:7-9``.

The examples are written to ``--out``/``NAME.json`` (``contract.enrolment``); ``pantomime
serve --enrolments FOLDER`` (``PANTOMIME_ENROLMENTS``) gives each enrolled user's stream the
library with their examples. Nothing changes for anybody else, and without ``--enrolments``
the service uses the library's flights alone.

Examples::

    pantomime enrol --user alice                      # live, from a tracker on Zenoh
    pantomime enrol --user alice --recording takes.csv --takes take_off:2-4,hover:6-8
"""

from __future__ import annotations

import argparse
import sys
import threading
import time
from pathlib import Path

import numpy as np

from contract.enrolment import save_examples
from recogniser.enrolment import EnrolmentError, Take, enrol
from recogniser.joints import JOINTS
from recogniser.track import JointTrack, RecordingError
from recogniser.types import BEHAVIOURS


def parse_takes(text: str) -> list[Take]:
    """``behaviour:start-end,...`` as takes (ValueError naming the bad part)."""
    takes = []
    for part in (p.strip() for p in text.split(",") if p.strip()):
        try:
            behaviour, span = part.split(":")
            start, end = (float(v) for v in span.split("-"))
            takes.append(Take(behaviour.strip(), start, end))
        except ValueError:
            raise ValueError(
                f"take {part!r}: expected behaviour:start-end in seconds, e.g. hover:6-8.5"
            ) from None
    if not takes:
        raise ValueError("no takes given")
    return takes


EXAMPLE = "pantomime enrol --user alice --recording takes.csv --takes take_off:2-4,hover:6-8"


def configure(parser: argparse.ArgumentParser) -> None:
    from tracker.cli import add_zenoh_arguments

    parser.description = __doc__.split("\n\n")[0].replace("\n", " ")
    parser.add_argument("--user", required=True, help="who enrols (their Zenoh user id)")
    parser.add_argument("--out", type=Path, default=Path("enrolments"), help="folder")
    parser.add_argument("--library", default="synthetic", help="behaviour library")
    parser.add_argument("--recording", help="take the takes from this recording, not live")
    parser.add_argument("--takes", help="with --recording: behaviour:start-end,...")
    parser.add_argument(
        "--behaviours", nargs="+", default=list(BEHAVIOURS), help="live: what to ask for"
    )
    parser.add_argument("--per-behaviour", type=int, default=2, help="live: takes of each")
    parser.add_argument("--take-seconds", type=float, default=4.0, help="live: seconds a take")
    parser.add_argument("--connect", action="append", help="live: Zenoh endpoint")
    parser.add_argument("--mode", default="peer", choices=("peer", "client"))
    add_zenoh_arguments(parser)


def run(args: argparse.Namespace) -> int:
    from service.library import train

    try:
        model, config = train(args.library)
        if args.recording:
            if not args.takes:
                raise ValueError("--recording needs --takes behaviour:start-end,...")
            track, takes = _recorded(args.recording), parse_takes(args.takes)
        else:
            track, takes = _live(args)
        examples = enrol(model, config, track, takes)
        path = save_examples(args.out, args.user, examples)
    except (EnrolmentError, RecordingError, ValueError, FileNotFoundError) as error:
        print(f"pantomime enrol: {error}", file=sys.stderr)
        return 2
    counts = {b: examples.behaviours.count(b) for b in dict.fromkeys(examples.behaviours)}
    print(
        f"enrolled {args.user}: {', '.join(f'{b} {n}' for b, n in counts.items())} "
        f"-> {path} (serve with --enrolments {args.out})"
    )
    return 0


def _recorded(path: str) -> JointTrack:
    from tracker.load import load_any

    tracks = load_any(path)
    if len(tracks) != 1:
        raise ValueError(f"{path}: expected one recording, found {len(tracks)}")
    return tracks[0]


class _Frames:
    """The user's frames as they arrive on Zenoh (a subscriber's callback appends)."""

    def __init__(self) -> None:
        self.times: list[float] = []
        self.positions: list[np.ndarray] = []
        self.lock = threading.Lock()

    def add(self, sample) -> None:
        from contract.payload import PayloadError, decode_frame

        try:
            frame = decode_frame(bytes(sample.payload))
        except PayloadError:
            return  # a malformed frame is not a take: the service counts them, we skip them
        with self.lock:
            if not self.times or frame.time > self.times[-1]:
                self.times.append(frame.time)
                self.positions.append(frame.positions)

    def latest(self) -> float | None:
        with self.lock:
            return self.times[-1] if self.times else None

    def track(self) -> JointTrack:
        with self.lock:
            return JointTrack(np.array(self.times), np.array(self.positions), JOINTS)


def _live(args: argparse.Namespace, say=print, sleep=time.sleep) -> tuple[JointTrack, list[Take]]:
    """Ask for each take on the terminal and read the user's frames from Zenoh meanwhile."""
    import zenoh

    from contract import keys
    from contract.session import make_config
    from tracker.cli import zenoh_credentials

    frames = _Frames()
    connect = args.connect or ["tcp/127.0.0.1:7447"]
    config = make_config(args.mode, None, connect, zenoh_credentials(args))
    with zenoh.open(config) as session:
        subscriber = session.declare_subscriber(keys.joints(args.user), frames.add)
        say(f"waiting for {args.user}'s tracker on {', '.join(connect)} ...")
        for _ in range(int(30 / 0.1)):
            if frames.latest() is not None:
                break
            sleep(0.1)
        else:
            raise ValueError(f"no frames of {args.user} on {', '.join(connect)} in 30 s")
        takes = []
        for behaviour in args.behaviours:
            for k in range(args.per_behaviour):
                say(f"mime {behaviour} ({k + 1} of {args.per_behaviour}): get ready ...")
                sleep(1.5)
                say("   ... now")
                start = frames.latest()
                sleep(args.take_seconds)
                end = frames.latest()
                if start is None or end is None or not end > start:
                    raise ValueError(f"the {behaviour} take got no frames: is the tracker on?")
                takes.append(Take(behaviour, start, end))
                say("   ... and rest")
                sleep(1.0)
        subscriber.undeclare()
    return frames.track(), takes
