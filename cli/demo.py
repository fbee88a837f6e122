"""``pantomime demo`` (``make demo``): the whole product on one machine, no camera.

1. The simulator (``sim/``) starts a quadrotor on a free loopback UDP port.
2. The service starts: Zenoh peer on a free loopback TCP port, REST on a free port, the
   recogniser trained on the synthetic behaviour library (no human examples), the drone
   adapter connected through MAVSDK, gesture control on.
3. The scripted user takes control over REST (with the token, the documented way).
4. A scripted person publishes joint frames over Zenoh at 30 frames/s, in real time,
   miming take-off, hover, circle, summon and land, with noise, sway and idle pauses.
5. The terminal shows each decision and each command as it happens. At the end: a summary
   (each mime, what was recognised, the time from the mime's end to the command) and a PNG
   of the flight path with the decisions marked.

The exit code is 0 only if the drone did what was mimed: every mime's command was issued in
order and succeeded, it climbed, it came towards the user on summon, it never came within
the safety distance of the user (2 m), and it landed.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import json
import math
import secrets
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from recogniser.types import BEHAVIOURS, NO_GESTURE
from service.library import SYNTHETIC, train
from service.testing import loopback_endpoint
from tracker.scripted_mime import MimeSegment, scripted_session

USER = "demo"
# The person stands 8 m north of the take-off point. The scripted tracker says so in every
# frame (``user_ned``), as a tracker with a surveyed camera would; the service is configured
# with home as the user's position, so a summon that reaches the user proves the tracked
# position was used.
USER_POSITION_NED = (8.0, 0.0, 0.0)
SUMMON_REACHED_M = 4.5  # the service stops 3.5 m short of the user; allow 1 m for the flight
SAFETY_DISTANCE_M = 2.0  # the drone is never to come nearer the user (docs/safety.md)
DEFAULT_MIMES = ("take_off", "hover", "circle", "summon", "land")
PAUSE_S = (6.0, 8.0)  # rest between mimes (s)


EXAMPLE = "pantomime demo --mimes take_off,hover,land"


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seed", type=int, default=1, help="seed of the scripted person")
    parser.add_argument("--library", default=SYNTHETIC)
    parser.add_argument("--mimes", default=",".join(DEFAULT_MIMES), help="comma-separated mimes")
    parser.add_argument("--out", default="out/demo", help="folder for the flight plot")
    parser.add_argument(
        "--vehicle",
        help="MAVSDK URL of an external autopilot to fly instead of the built-in simulator "
        "(e.g. udpin://127.0.0.1:14540 for PX4 SITL on this machine)",
    )


@dataclass
class DemoLog:
    """What happened, on the demo's wall clock (seconds from the first frame)."""

    decisions: list[tuple[float, str, float]] = field(default_factory=list)
    intents: list[tuple[float, str]] = field(default_factory=list)
    track: list[tuple[float, float, float, float]] = field(default_factory=list)  # t, n, e, alt


def _publish(endpoint: str, track, started: threading.Event, t0: list[float]) -> None:
    """The scripted tracker: a Zenoh peer publishing frames in real time."""
    import zenoh

    from contract import keys
    from contract.session import make_config
    from tracker.publish import publish_tracks, wait_for_subscriber

    with zenoh.open(make_config("peer", connect=[endpoint])) as session:
        # The service must be subscribed before the first frame (Zenoh drops earlier puts),
        # and the demo's clock starts at the first frame.
        probe = session.declare_publisher(keys.joints(USER))
        wait_for_subscriber(probe, 10.0)
        probe.undeclare()
        t0.append(time.monotonic())
        started.set()
        publish_tracks(session, USER, [track], user_ned=USER_POSITION_NED, clock_origin=t0[0])


def run(args: argparse.Namespace) -> int:
    mimes = tuple(m.strip() for m in args.mimes.split(",") if m.strip())
    unknown = [m for m in mimes if m not in BEHAVIOURS]
    if unknown:
        print(f"pantomime demo: unknown mime(s) {unknown}; choose from {', '.join(BEHAVIOURS)}")
        return 2
    session = asyncio.run(_session(mimes, args.vehicle, args.seed, args.library))
    if session.failure:
        print(f"demo FAILED: {session.failure}")
        return 1
    path = _plot(session.log, session.segments, Path(args.out))
    ok = _summary(session)
    print(f"\nflight plot: {path}")
    print("demo passed" if ok else "demo FAILED")
    return 0 if ok else 1


@dataclass
class Session:
    """A scripted person's session through the whole product, and what became of it."""

    mimes: tuple[str, ...]
    segments: list[MimeSegment] = field(default_factory=list)
    log: DemoLog = field(default_factory=DemoLog)
    commands: list = field(default_factory=list)  # the person's CommandRecords, in order
    landed: bool = False
    metrics: dict = field(default_factory=dict)
    failure: str = ""

    @property
    def commanded(self) -> int:
        """Mimes commanded in the order mimed (not counting stops), each done ``"ok"``."""
        actions = [a for _, a in self.log.intents if a != "stop"]
        count = 0
        for mime, action, record in zip(self.mimes, actions, self.commands, strict=False):
            if mime != action or record.result != "ok":
                break
            count += 1
        return count

    @property
    def closest_m(self) -> float:
        """The least horizontal distance from the drone to the user over the session."""
        user = USER_POSITION_NED
        gaps = [math.hypot(n - user[0], e - user[1]) for _, n, e, _ in self.log.track]
        return min(gaps, default=math.inf)

    @property
    def take_off_s(self) -> float:
        """Seconds from the take-off command until the drone held its height."""
        record = next((r for r in self.commands if r.intent.action == "take_off"), None)
        return record.duration_s if record is not None else math.nan


def fly_session(vehicle: str | None = None, seed: int = 1, library: str = SYNTHETIC) -> Session:
    """The demo's session (take-off, hover, circle, summon, land) on ``vehicle`` (default:
    the built-in simulator), without the plot: for the flight benchmark."""
    return asyncio.run(_session(DEFAULT_MIMES, vehicle, seed, library))


async def _session(mimes: tuple[str, ...], vehicle: str | None, seed: int, library: str) -> Session:
    import httpx

    from service.main import serving
    from service.settings import ServiceSettings
    from sim import SimSettings, running
    from sim.testing import free_udp_port

    model, config = train(library)
    # The person waits for the drone between mimes, as someone watching it would: PX4 takes
    # 7-12 s to take off and 8-10 s to fly a summon (docs/sim.md).
    track, segments = scripted_session(mimes, idle=PAUSE_S, random_state=seed)
    session = Session(mimes, segments)
    token = secrets.token_urlsafe(16)
    read_token = secrets.token_urlsafe(12)  # printed: the console needs one to show anything
    endpoint = loopback_endpoint()
    print(f"recogniser: trained on the {library} library ({', '.join(model.classes)})")
    with contextlib.ExitStack() as stack:
        if not vehicle:
            sim = stack.enter_context(
                running(SimSettings(base_port=free_udp_port(), speed=1.0, seed=seed))
            )
            vehicle = sim.connection_urls[0]
        settings = ServiceSettings(
            port=0,
            token=token,
            read_token=read_token,
            drone_url=vehicle,
            zenoh_listen=[endpoint],
            gesture_control=True,
        )
        async with serving(settings, model=model, config=config) as (service, url):
            print(f"service: REST {url}/docs, Zenoh {endpoint}, vehicle {settings.drone_url}")
            print(
                f"watch it in the operator's console: {url}/console/ "
                f"(type the read token {read_token})"
            )
            drone = service.drone
            assert drone is not None
            if not await drone.wait_connected(30.0):
                session.failure = f"no vehicle connected on {vehicle}"
                return session
            if not await _wait_ready(drone, 30.0):
                session.failure = "the vehicle never became ready to arm"
                return session
            async with httpx.AsyncClient(base_url=url) as client:
                reply = await client.post(
                    "/control/take",
                    json={"user": USER},
                    headers={"Authorization": f"Bearer {token}"},
                )
                reply.raise_for_status()
            print(f"user {USER!r} has control; gesture control on\n")
            events = service.listen()
            started, t0 = threading.Event(), list[float]()
            publisher = threading.Thread(
                target=_publish, args=(endpoint, track, started, t0), daemon=True
            )
            publisher.start()
            await asyncio.get_running_loop().run_in_executor(None, started.wait, 10.0)
            await _follow(service, events, publisher, t0[0], session.log)
            session.landed = await _wait_landed(service, t0[0], session.log, timeout=40.0)
            asked = sum(1 for _, action in session.log.intents if action != "stop")

            def answered() -> list:
                return [c for c in drone.commands if c.intent.source == USER]

            deadline = time.monotonic() + 10.0  # the last record comes just after touchdown
            while len(answered()) < asked and time.monotonic() < deadline:
                await asyncio.sleep(0.1)
            session.commands = answered()
            session.metrics = service.metrics()
    return session


async def _follow(service, events: asyncio.Queue, publisher: threading.Thread, t0, log) -> None:
    """Print decisions and intents live while the person mimes; sample the flight path."""
    next_sample = 0.0
    while publisher.is_alive() or not events.empty():
        try:
            event = await asyncio.wait_for(events.get(), timeout=0.1)
        except TimeoutError:
            event = None
        now = time.monotonic() - t0
        if now >= next_sample:
            _sample(service, now, log)
            next_sample = now + 0.2
        if event is None:
            continue
        if event["type"] == "decision" and event["changed"]:
            behaviour = event["behaviour"]
            print(f"{now:6.2f} s  recognised {behaviour:<10} p={event['confidence']:.2f}")
            if behaviour != NO_GESTURE:
                log.decisions.append((now, behaviour, event["confidence"]))
        elif event["type"] == "intent":
            print(f"{now:6.2f} s  drone      {event['action']:<10} ({event['reason']})")
            log.intents.append((now, event["action"]))


def _sample(service, now: float, log: DemoLog) -> None:
    state = service.drone.state
    if state.field_ned is not None:
        north, east, down = state.field_ned
        log.track.append((now, north, east, -down))


async def _wait_ready(drone, timeout: float) -> bool:
    """Healthy (armable) and placed in the field frame."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        state = drone.state
        if state.health_ok and state.field_ned is not None:
            return True
        await asyncio.sleep(0.1)
    return False


async def _wait_landed(service, t0: float, log: DemoLog, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        state = service.drone.state
        _sample(service, time.monotonic() - t0, log)
        if log.intents and log.intents[-1][1] == "land" and not state.armed and not state.in_air:
            return True
        if not log.intents or log.intents[-1][1] != "land":
            return False  # no land was commanded: nothing to wait for
        await asyncio.sleep(0.2)
    return False


def _summary(session: Session) -> bool:
    mimes, segments, log, landed = session.mimes, session.segments, session.log, session.landed
    print("\nsummary")
    results = session.commands
    ok = [a for _, a in log.intents if a != "stop"] == list(mimes)
    for index, segment in enumerate(segments):
        intent = log.intents[index] if index < len(log.intents) else None
        result = results[index].result if index < len(results) else "(not run)"
        if intent is None:
            print(f"  {segment.behaviour:<10} -> nothing was commanded")
            continue
        delay = intent[0] - segment.end
        print(
            f"  {segment.behaviour:<10} -> {intent[1]:<10} command {delay:+.2f} s after the "
            f"mime ended; drone: {result}"
        )
    ok &= len(results) >= len(mimes) and all(r.result == "ok" for r in results[: len(mimes)])
    heights = [alt for _, _, _, alt in log.track]
    if "take_off" in mimes:
        climbed = bool(heights) and max(heights) > 2.0
        print(f"  climbed to {max(heights, default=0.0):.1f} m")
        ok &= climbed
    if "summon" in mimes:
        ok &= _came_closer(log, segments)
    closest = session.closest_m
    safe = closest >= SAFETY_DISTANCE_M
    print(
        f"  closest approach to the user: {closest:.2f} m "
        f"({'outside' if safe else 'INSIDE'} the {SAFETY_DISTANCE_M:g} m safety distance)"
    )
    ok &= safe
    if "land" in mimes:
        print(f"  landed and disarmed: {'yes' if landed else 'NO'}")
        ok &= landed
    print(f"  service metrics: {json.dumps(session.metrics['decision_to_intent_ms'])}")
    return bool(ok)


def _came_closer(log: DemoLog, segments: list[MimeSegment]) -> bool:
    summon = next(s for s in segments if s.behaviour == "summon")
    user = np.array(USER_POSITION_NED[:2])
    before = [np.hypot(*(np.array((n, e)) - user)) for t, n, e, _ in log.track if t <= summon.end]
    after = [np.hypot(*(np.array((n, e)) - user)) for t, n, e, _ in log.track if t > summon.end]
    if not before or not after:
        return False
    print(f"  summon: distance to the user {before[-1]:.1f} m -> {min(after):.1f} m")
    # It came closer, and to the tracked user: the configured position (home) is 8 m away.
    return min(after) < before[-1] - 1.0 and min(after) < SUMMON_REACHED_M


def _plot(log: DemoLog, segments: list[MimeSegment], folder: Path) -> Path:
    """The flight from above and its height over time, every label clear of the data and
    of each other: legends outside the axes, labels in bands above and below the curve."""
    from evaluation.reports import pyplot, save_figure

    plt = pyplot()
    track = np.array(log.track) if log.track else np.zeros((0, 4))
    figure, (top, side) = plt.subplots(
        1, 2, figsize=(12, 5.2), gridspec_kw={"width_ratios": [1, 1.6]}
    )
    _top_view(top, track, log)
    _height_view(side, track, log, segments)
    return save_figure(figure, folder / "flight.png", dpi=110)


# Command markers, in the order commands were given: several may share a spot (take-off,
# hover and circle all start above the take-off point), so each is hollow and smaller than
# the one before, and they show as rings inside each other.
_MARKERS = ("o", "s", "D", "^", "v", "P", "X", "h")
_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")


def _top_view(axes, track: np.ndarray, log: DemoLog) -> None:
    user_n, user_e = USER_POSITION_NED[0], USER_POSITION_NED[1]
    axes.plot(track[:, 2], track[:, 1], color="0.3", lw=1.2, label="flight path")
    axes.plot(user_e, user_n, "k*", ms=13, label="user")
    for number, (t, action) in enumerate(log.intents):
        if not len(track):
            break
        i = min(int(np.searchsorted(track[:, 0], t)), len(track) - 1)
        axes.plot(
            track[i, 2],
            track[i, 1],
            _MARKERS[number % len(_MARKERS)],
            ms=max(16 - 2.5 * number, 5),
            mfc="none",
            mew=2,
            color=_COLOURS[number % len(_COLOURS)],
            label=f"{number + 1}. {action} at {t:.0f} s",
        )
    # A square window around everything drawn, so that equal axes do not squash it.
    east = np.r_[track[:, 2], user_e, 0.0]
    north = np.r_[track[:, 1], user_n, 0.0]
    half = max(np.ptp(east), np.ptp(north)) / 2 + 1.5
    middle_e, middle_n = (east.max() + east.min()) / 2, (north.max() + north.min()) / 2
    axes.set_xlim(middle_e - half, middle_e + half)
    axes.set_ylim(middle_n - half, middle_n + half)
    axes.set(xlabel="east (m)", ylabel="north (m)", title="top view", aspect="equal")
    axes.grid(alpha=0.3)
    axes.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, frameon=False)


def _height_view(axes, track: np.ndarray, log: DemoLog, segments: list[MimeSegment]) -> None:
    axes.plot(track[:, 0], track[:, 3], color="0.3", lw=1.2)
    peak = max(float(track[:, 3].max()) if len(track) else 0.0, 1.0)
    # Bands: commands above the highest point of the flight, mimes below the ground.
    top, bottom = peak * 1.75, -peak * 0.3
    axes.set_ylim(bottom, top)
    end = max([float(track[-1, 0]) if len(track) else 0.0] + [s.end for s in segments] + [1.0])
    axes.set_xlim(0.0, end * 1.02)
    gap = end * 0.018  # the least distance between two labels' anchors (about 12 px)
    last = -np.inf
    for t, action in log.intents:
        span = top - bottom  # from the ground to just above the flight: clear of the labels
        axes.axvline(t, -bottom / span, (peak * 1.05 - bottom) / span, ls="--", lw=0.8, color="k")
        x = max(t, last + gap)
        last = x
        axes.text(x, top - 0.04 * (top - bottom), action, rotation=90, ha="center", va="top",
                  fontsize=8)  # fmt: skip
    row_end = [-np.inf, -np.inf]  # mime labels alternate between two rows when close
    for segment in segments:
        axes.axvspan(segment.start, segment.end, alpha=0.15)
        middle = (segment.start + segment.end) / 2
        row = 0 if row_end[0] < middle - 4 * gap else 1
        row_end[row] = middle
        y = bottom * (0.35 if row == 0 else 0.75)
        axes.text(middle, y, segment.behaviour, ha="center", va="center", fontsize=8)
    axes.axhline(0.0, color="0.6", lw=0.8)
    axes.set_yticks([tick for tick in axes.get_yticks() if 0 <= tick <= peak * 1.25])
    axes.set(xlabel="time (s)", ylabel="height (m)")
    axes.set_title("height: mimes shaded (named below), commands dashed (named above)", fontsize=11)
