"""The service's two numbers: mime-to-command latency, and users per core.

Latency
    The whole product as ``make demo`` runs it (simulator, MAVSDK, Zenoh, the service, a
    scripted person publishing in real time), for several scripted sessions. For every mime
    the latency is the wall time from publishing the last frame of its stroke to the drone
    adapter starting the MAVLink command for it. It includes the recogniser's inherent
    delay (windows, Hanning vote, dwells), which is most of it; the service's own part
    (decision in, intent out) is reported beside it.

Users per core
    A publisher *process* sends U users' joint frames at 30 frames/s over Zenoh on loopback;
    this process runs the service's per-frame path (Zenoh subscriber, payload decoding,
    one decision maker per user). CPU seconds of this process per frame received give the
    users one core keeps up with at 30 frames/s; the run also reports whether every frame
    arrived.

Run: ``python -m bench.service_bench [--quick]`` (about 3 minutes; quick: one session, 20 users).
"""

from __future__ import annotations

import asyncio
import socket
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np

COMMAND = "python -m bench.service_bench"


def _endpoint() -> str:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return f"tcp/127.0.0.1:{s.getsockname()[1]}"


def _publish(endpoint: str, user: str, track, segments, stroke_ends: dict, started) -> None:
    import zenoh

    from contract import keys
    from contract.payload import encode_frame
    from contract.session import make_config

    pending = list(segments)
    with zenoh.open(make_config(connect=[endpoint])) as session:
        publisher = session.declare_publisher(keys.joints(user))
        time.sleep(0.5)
        started.set()
        t0 = time.monotonic()
        for t, frame in zip(track.times, track.positions, strict=True):
            delay = t0 + (t - track.times[0]) - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            publisher.put(encode_frame(time.monotonic(), frame))
            while pending and t >= pending[0].end:
                stroke_ends[pending.pop(0).behaviour] = time.time()
        publisher.undeclare()


async def _one_session(seed: int, model, config) -> tuple[list[float], list[float]]:
    from service.main import serving
    from service.settings import ServiceSettings
    from sim import SimSettings, running
    from sim.testing import free_udp_port
    from tracker.scripted_mime import scripted_session

    track, segments = scripted_session(random_state=seed)
    endpoint = _endpoint()
    with running(SimSettings(base_port=free_udp_port(), speed=1.0, seed=seed)) as sim:
        settings = ServiceSettings(
            port=0,
            drone_url=sim.connection_urls[0],
            zenoh_listen=[endpoint],
            gesture_control=True,
            user_position_ned=(8.0, 0.0, 0.0),
        )
        async with serving(settings, model=model, config=config) as (service, _):
            await service.drone.wait_connected(30.0)
            service.gate.take_control("bench")
            ends: dict[str, float] = {}
            started = threading.Event()
            thread = threading.Thread(
                target=_publish, args=(endpoint, "bench", track, segments, ends, started)
            )
            thread.start()
            await asyncio.get_running_loop().run_in_executor(None, thread.join)
            await asyncio.sleep(3.0)  # the last command follows the last mime
            # A command is logged when it completes (a landing: once disarmed): wait for all.
            asked = sum(1 for i in service.intents if i["source"] == "bench")
            for _ in range(200):
                commands = [c for c in service.drone.commands if c.intent.source == "bench"]
                if len(commands) >= asked:
                    break
                await asyncio.sleep(0.1)
            internal = list(np.array(service.intent_latency_s) * 1e3)
    latencies = []
    for command in commands:
        end = ends.get(command.intent.action)
        if end is not None:
            latencies.append(command.started - end)
    return latencies, internal


def _latency(quick: bool) -> list[dict]:
    from service.library import train

    model, config = train()
    mime, internal = [], []
    for seed in (1,) if quick else (1, 2, 3):
        a, b = asyncio.run(_one_session(seed, model, config))
        mime += a
        internal += b
    mime_ms = np.array(mime) * 1e3
    return [
        {
            "quantity": f"last frame of a mime -> MAVLink command, median ({len(mime)} mimes)",
            "value": round(float(np.median(mime_ms)), 0),
            "unit": "ms",
            "command": COMMAND,
        },
        {
            "quantity": "last frame of a mime -> MAVLink command, p99",
            "value": round(float(np.percentile(mime_ms, 99)), 0),
            "unit": "ms",
            "command": COMMAND,
        },
        {
            "quantity": "of which the service: decision in -> intent out, median / p99",
            "value": f"{np.median(internal):.2f} / {np.percentile(internal, 99):.2f}",
            "unit": "ms",
            "command": COMMAND,
        },
    ]


_PUBLISHER = textwrap.dedent(
    """
    import sys, time
    import zenoh
    from contract import keys
    from contract.payload import encode_frame
    from contract.session import make_config
    from tracker.scripted_mime import scripted_session
    endpoint, users, seconds = sys.argv[1], int(sys.argv[2]), float(sys.argv[3])
    track, _ = scripted_session(random_state=0)
    with zenoh.open(make_config(connect=[endpoint])) as session:
        publishers = [session.declare_publisher(keys.joints(f"u{i}")) for i in range(users)]
        time.sleep(1.0)
        t0 = time.monotonic()
        sent = 0
        n = int(seconds * 30)
        for k in range(n):
            delay = t0 + k / 30 - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            frame = track.positions[k % track.n_frames]
            now = time.monotonic()
            for p in publishers:
                p.put(encode_frame(now, frame))
                sent += 1
        time.sleep(1.0)
        print(sent)
    """
)


def _users_per_core(users: int, seconds: float) -> list[dict]:
    from contract.session import make_config
    from service.hub import StreamHub
    from service.library import train
    from service.zenoh_bridge import ZenohBridge

    model, config = train()
    hub = StreamHub(model, config, max_users=users + 1)
    endpoint = _endpoint()
    with ZenohBridge(hub, make_config(listen=[endpoint])):
        cpu = time.process_time()
        wall = time.perf_counter()
        sent = subprocess.run(
            [sys.executable, "-c", _PUBLISHER, endpoint, str(users), str(seconds)],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.split()[-1]
        cpu = time.process_time() - cpu
        wall = time.perf_counter() - wall
    received = hub.metrics.frames_in
    per_frame_us = cpu / max(received, 1) * 1e6
    return [
        {
            "quantity": f"service CPU per frame, {users} users x 30 frames/s over Zenoh",
            "value": round(per_frame_us, 1),
            "unit": "us",
            "command": COMMAND,
        },
        {
            "quantity": "users at 30 frames/s one core keeps up with (from that CPU cost)",
            "value": int(1e6 / (30 * per_frame_us)),
            "unit": "users",
            "command": COMMAND,
        },
        {
            "quantity": f"frames received / sent in that run ({wall:.0f} s wall)",
            "value": f"{received} / {sent}",
            "unit": "frames",
            "command": COMMAND,
        },
    ]


def measure(quick: bool = False) -> list[dict]:
    rows = _latency(quick)
    rows += _users_per_core(20 if quick else 60, 5.0 if quick else 10.0)
    return rows


if __name__ == "__main__":
    from bench import script

    raise SystemExit(script(measure, __doc__))
