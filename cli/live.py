"""``pantomime live``: the whole product on one machine with a webcam.

One command starts, in one process:

1. the simulated quadrotor (``sim/``), unless ``--vehicle URL`` names another autopilot
   (PX4 SITL, a real vehicle's MAVSDK link);
2. the service (``service/``): Zenoh on a loopback port, REST and the operator's console on
   ``--port``, a control token made up for this run and printed;
3. the camera tracker (``tracker/``): ``--camera N`` (or ``--video FILE`` /
   ``--images FOLDER`` to replay footage), publishing the person's joints as ``--user``.

Gesture control starts **off**, as in ``pantomime serve``: an operator gives the user
control and turns gestures on from the console or REST with the printed token. ``--fly``
does both at start, for someone alone with a webcam and the simulator (the default); it
refuses with an external ``--vehicle`` unless ``--fly-external`` is given too.

The tracker's backend is BlazePose where it is installed (``make install``); it is started
before anything else, so a missing one is said first with the command that fixes it. The
thesis backend (``--backend thesis``) needs its pose model (``pantomime track train``);
``live`` trains it once if it is missing (about 1.5 minutes here) unless ``--no-train``.

A replayed ``--video`` or ``--images`` ends, but the service and the console stay up (the
drone may still be flying, the console still shows what happened) until Ctrl-C, or
``--exit-at-end``. Ctrl-C stops everything. The terminal shows tracking gained and lost,
each change of behaviour, and each command sent to the drone.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import secrets
import sys
import threading
from collections.abc import Callable

from tracker.track_cmd import add_tracking_options

USER = "pilot"
SIMULATED_USER_NED = (8.0, 0.0, 0.0)  # where the person stands from the simulated drone
VIEW_HZ = 5.0  # annotated camera frames a second for the operator's console


EXAMPLE = "pantomime live --camera 0 --fly"


def configure(parser: argparse.ArgumentParser) -> None:
    add_tracking_options(parser, user=USER)
    parser.set_defaults(publish_view=VIEW_HZ)  # the console shows the camera by default
    parser.add_argument("--no-train", action="store_true", help="never train a missing model")
    parser.add_argument("--vehicle", help="MAVSDK URL of an external autopilot (default: sim)")
    parser.add_argument("--port", type=int, default=8000, help="REST and console port")
    parser.add_argument("--fly", action="store_true", help="give the user control, gestures on")
    parser.add_argument(
        "--fly-external", action="store_true", help="allow --fly with --vehicle (a real vehicle)"
    )
    parser.add_argument("--frames", type=int, help="stop after this many camera frames")
    parser.add_argument("--speed", type=float, default=1.0, help="replay speed of --video")
    parser.add_argument(
        "--exit-at-end",
        action="store_true",
        help="stop everything when --video/--images ends (default: keep the service and "
        "console up until Ctrl-C)",
    )


def run(args: argparse.Namespace) -> int:
    sys.stdout.reconfigure(line_buffering=True)  # type: ignore[union-attr]  # lines as they happen, also into a pipe
    if args.fly and args.vehicle and not args.fly_external:
        print(
            "pantomime live: --fly with --vehicle flies a real autopilot by gestures from the "
            "start; add --fly-external if that is what you want",
            file=sys.stderr,
        )
        return 2
    if args.camera is None and args.video is None and args.images is None:
        args.camera = 0
    from tracker.camera.backends import BackendUnavailable, make_backend, resolve
    from tracker.track_cmd import backend_options, tracking_settings

    if (
        resolve(args.backend) == "thesis"
        and args.thesis_model is None
        and not _model_ready(args.no_train)
    ):
        return 2
    try:
        settings = tracking_settings(args)
        backend = make_backend(settings.backend, backend_options(settings))
    except (BackendUnavailable, ValueError, OSError) as error:
        print(f"pantomime live: {error}", file=sys.stderr)
        return 2
    if backend.note:
        print(f"note: {backend.note}")
    try:
        return asyncio.run(_live(args, backend))
    except KeyboardInterrupt:
        print("stopped")
        return 0
    finally:
        backend.backend.close()


def _model_ready(no_train: bool) -> bool:
    """The thesis pose model exists, or has just been trained."""
    from tracker.thesis import ModelFileError, load_model
    from tracker.thesis.model import default_model_path

    try:
        load_model()
        return True
    except ModelFileError:
        pass
    path = default_model_path()
    if no_train:
        print(f"pantomime live: no pose model at {path}; run `pantomime track train`")
        return False
    print(f"the thesis pose model is missing ({path}): training it once (about 1.5 min)...")
    from tracker.thesis import train_cmd

    parser = argparse.ArgumentParser(prog="pantomime track train")
    train_cmd.configure(parser)
    return train_cmd.run(parser.parse_args([])) == 0


async def _live(args: argparse.Namespace, backend) -> int:
    import httpx

    from service.main import serving
    from service.settings import ServiceSettings
    from service.testing import loopback_endpoint
    from sim import SimSettings, running
    from sim.testing import free_udp_port

    token = secrets.token_urlsafe(16)
    endpoint = loopback_endpoint()
    with contextlib.ExitStack() as stack:
        where: dict = {}
        if args.vehicle:
            vehicle = args.vehicle
        else:
            sim = stack.enter_context(running(SimSettings(base_port=free_udp_port())))
            vehicle = sim.connection_urls[0]
            # The simulated drone takes off at home; the person stands 8 m north of it (a
            # take-off beside the user is refused: docs/safety.md, the safety distance).
            where = {"user_position_ned": SIMULATED_USER_NED}
        settings = ServiceSettings(
            port=args.port, token=token, drone_url=vehicle, zenoh_listen=[endpoint], **where
        )
        async with serving(settings) as (service, url):
            print(f"service: REST {url} (docs {url}/docs), vehicle {vehicle}")
            print(f"operator's console: open {url}/console/")
            print(f"control token for this run: {token}")
            if args.fly:
                async with httpx.AsyncClient(base_url=url) as client:
                    auth = {"Authorization": f"Bearer {token}"}
                    for path, body in (("/control/take", {"user": args.user}),
                                       ("/control/gestures", {"enabled": True})):  # fmt: skip
                        (await client.post(path, json=body, headers=auth)).raise_for_status()
                print(f"{args.user} has control; gesture control ON")
            else:
                print("gesture control off: give the user control and turn gestures on first")
            events = service.listen()
            done = threading.Event()
            tracker = threading.Thread(
                target=_track, args=(args, endpoint, done, backend), name="tracker", daemon=True
            )
            tracker.start()
            try:
                await _print_events(events, done)
                tracker.join(timeout=5)
                _print_metrics(service)
                if args.camera is None and not args.exit_at_end:
                    print(
                        f"the {'video' if args.video else 'images'} ended; the service and the "
                        f"console ({url}/console/) stay up: Ctrl-C to stop"
                    )
                    await _print_events(events, threading.Event())  # until Ctrl-C
            except asyncio.CancelledError:  # Ctrl-C while waiting
                _print_metrics(service)
                raise
    return 0


def _print_metrics(service) -> None:
    metrics = service.metrics()
    print(
        f"service: {metrics['frames_in']} frames in ({metrics['frames_dropped']} dropped), "
        f"{metrics['decisions']} decisions, {metrics['intents']} intents",
        flush=True,
    )


def _track(args: argparse.Namespace, endpoint: str, done: threading.Event, backend) -> None:
    """The tracker, in its own thread: publishes to the service's Zenoh endpoint."""
    from tracker.track_cmd import track, tracking_settings

    try:
        settings = tracking_settings(args, connect=(endpoint,))
        summary = track(settings, on_frame=_tracking_lines(args.user), backend=backend)
        print(
            f"tracker: {summary.frames} frames, {summary.fps:.1f} fps, {summary.note}".rstrip(", "),
            flush=True,
        )
    except Exception as error:  # the tracker failing must not leave the service hanging
        print(f"tracker stopped: {error}", file=sys.stderr)
    finally:
        done.set()


def _tracking_lines(user: str) -> Callable:
    state: dict[str, bool | None] = {"tracked": None}

    def on_frame(tracked) -> None:
        if tracked.pose.tracked != state["tracked"]:
            state["tracked"] = tracked.pose.tracked
            what = "tracked" if tracked.pose.tracked else f"not tracked ({tracked.pose.state})"
            print(f"{user}: {what}", flush=True)

    return on_frame


async def _print_events(events: asyncio.Queue, done: threading.Event) -> None:
    """Each change of behaviour and each drone command, until the tracker has finished."""
    while not done.is_set() or not events.empty():
        try:
            event = await asyncio.wait_for(events.get(), timeout=0.2)
        except TimeoutError:
            continue
        if event.get("type") == "decision" and event.get("changed"):
            print(f"{event['user']}: {event['behaviour']} (p={event['confidence']:.2f})")
        elif event.get("type") == "intent":
            print(f"drone: {event['action']} ({event['reason']})")
