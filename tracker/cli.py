"""``pantomime publish``: be a tracker without a camera, replaying recordings or a scripted mime.

Examples (a service running with ``pantomime serve --zenoh-listen tcp/127.0.0.1:7447``)::

    pantomime publish --scripted take_off,hover,land --connect tcp/127.0.0.1:7447
    pantomime publish my-gestures/ --user alice --speed 2 --connect tcp/127.0.0.1:7447
    pantomime publish ../shared/data/MSRC12/P1_1_1_p19.csv --loop 3 --connect ...

Errors (unreadable recordings, a vehicle track, bad options) are one line, exit 2.
"""

from __future__ import annotations

import argparse
import sys
import time


def _user_ned(text: str) -> tuple[float, float, float]:
    try:
        north, east, down = (float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected NORTH,EAST,DOWN in metres from home (e.g. 8,0,0), got {text!r}"
        ) from None
    return north, east, down


def add_zenoh_arguments(parser: argparse.ArgumentParser) -> None:
    """``--zenoh-user`` and ``--zenoh-password-file``: the tracker's Zenoh credentials, for a
    service or router that asks (the password may instead be in PANTOMIME_ZENOH_PASSWORD)."""
    parser.add_argument("--zenoh-user", help="Zenoh user name, when the service asks for one")
    parser.add_argument(
        "--zenoh-password-file",
        help="file whose first line is the Zenoh password (else $PANTOMIME_ZENOH_PASSWORD)",
    )


def zenoh_credentials(args: argparse.Namespace):
    """The credentials ``args`` name (ValueError if the password is missing), or None."""
    from contract.session import credentials_for

    return credentials_for(args.zenoh_user, args.zenoh_password_file)


EXAMPLE = "pantomime publish --scripted take_off,hover,land --connect tcp/127.0.0.1:7447"


def configure(parser: argparse.ArgumentParser) -> None:
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("path", nargs="?", help="a recording folder, recording CSV or dataset file")
    source.add_argument(
        "--scripted", metavar="MIMES", help="a scripted person miming e.g. take_off,hover,land"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the scripted person")
    parser.add_argument("--user", default="alice", help="user id the frames are published as")
    parser.add_argument("--connect", action="append", help="Zenoh endpoint, e.g. tcp/host:7447")
    parser.add_argument("--mode", default="peer", choices=("peer", "client"))
    parser.add_argument(
        "--speed", type=float, default=1.0, help="wall-clock speed-up; 0 = as fast as possible"
    )
    parser.add_argument("--loop", type=int, default=1, help="replay everything this many times")
    parser.add_argument(
        "--wait",
        type=float,
        default=30.0,
        help="seconds to keep trying to reach --connect, then to wait for a subscriber",
    )
    parser.add_argument(
        "--user-ned", type=_user_ned, help="send the user's position NORTH,EAST,DOWN (m from home)"
    )
    add_zenoh_arguments(parser)


def run(args: argparse.Namespace) -> int:
    from contract import keys
    from recogniser.track import RecordingError

    try:
        keys.check_user(args.user)
        if args.loop < 1 or not (args.speed >= 0):
            raise ValueError("--loop must be >= 1 and --speed >= 0")
        tracks = _load(args)
        credentials = zenoh_credentials(args)
    except (RecordingError, OSError, ValueError) as error:
        print(f"pantomime publish: {error}", file=sys.stderr)
        return 2
    import zenoh

    seconds = sum(t.duration for t in tracks) * args.loop
    print(
        f"publishing {len(tracks)} recording(s) x {args.loop} as {args.user!r} on "
        f"{keys.joints(args.user)} ({seconds:.1f} s of motion)"
    )
    try:
        sent = _publish(args, tracks, credentials)
    except zenoh.ZError as error:
        print(
            f"pantomime publish: no Zenoh session after {args.wait:g} s: {error}", file=sys.stderr
        )
        return 2
    except KeyboardInterrupt:  # Ctrl-C or SIGTERM: a clean stop
        print("interrupted")
        return 0
    print(f"sent {sent} frames")
    return 0


def _publish(args: argparse.Namespace, tracks: list, credentials) -> int:
    import zenoh

    from contract.session import make_config

    from .publish import publish_tracks

    def open_session():
        return zenoh.open(make_config(args.mode, connect=args.connect, credentials=credentials))

    with _open(open_session, args.wait) as session:
        return publish_tracks(
            session,
            args.user,
            tracks * args.loop,
            args.speed,
            args.user_ned,
            wait_for_subscriber_s=args.wait,
        )


def _open(open_session, wait_s: float):
    """Open a session, retrying each second for ``wait_s``: a tracker is often started before
    the router it connects to is listening (containers starting together, a service
    restarting)."""
    import zenoh

    deadline = time.monotonic() + wait_s
    while True:
        try:
            return open_session()
        except zenoh.ZError:
            if time.monotonic() >= deadline:
                raise
            time.sleep(1.0)


def _load(args: argparse.Namespace) -> list:
    """The tracks to publish; ValueError (before anything is sent) for a vehicle track."""
    from .publish import require_person

    return [require_person(track) for track in _read(args)]


def _read(args: argparse.Namespace) -> list:
    if args.scripted is not None:
        from recogniser.types import BEHAVIOURS

        from .scripted_mime import scripted_session

        mimes = [m.strip() for m in args.scripted.split(",") if m.strip()]
        unknown = [m for m in mimes if m not in BEHAVIOURS]
        if not mimes or unknown:
            raise ValueError(f"--scripted takes mimes from {', '.join(BEHAVIOURS)}; got {mimes}")
        track, _ = scripted_session(mimes, random_state=args.seed)
        return [track]
    from .load import load_any

    tracks = load_any(args.path)
    if not tracks:
        raise ValueError(f"no recordings found in {args.path}")
    return tracks
