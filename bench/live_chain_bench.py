"""The whole live chain on one core: camera frames -> joints -> recogniser -> MAVLink.

What ``pantomime live`` runs, assembled the same way: the camera tracker (a real webcam
clip, the held-out ``intel_asl_gestures`` clips one after another, paced at their 30
frames/s as a camera delivers them), its joints over Zenoh on loopback into the service
(decoding, the per-user recogniser stream, the safety gate with gesture control on and the
person in control), the drone adapter's MAVSDK link (``mavsdk_server``) to a simulated
quadrotor; the annotated camera view goes to the console 5 times a second, as ``live``
sends it. This process and every process it starts (the BlazePose worker,
``mavsdk_server``) are pinned to one CPU core; the simulated vehicle runs in a process of
its own, unpinned and not counted (it stands for the aircraft).

Measured per backend, in the same run (the peer: the other backend): the share of that one
core the chain used while keeping up with 30 frames/s (CPU seconds of this process and its
children over the wall time; the issue's target: at most half the core), CPU milliseconds
per frame, frames tracked against frames in the clips (a live camera drops what the
tracker cannot keep up with; here the replay is lossless, so falling behind shows as the
frame rate reached), the frames the service received, its decisions and the MAVLink
commands it sent (none is expected: nobody in these clips mimes a quadrotor; a command's
own cost, decision to MAVLink, is ``service_bench``'s).

Run: ``python -m bench.live_chain_bench [--quick]`` (``--quick``: four clips, about 10 s of
video per backend; else all eleven, about 27 s).
"""

from __future__ import annotations

import asyncio
import os
import subprocess
import sys
import threading
import time
from pathlib import Path

from .tracker_bench import VIDEO, _row

COMMAND = "python -m bench.live_chain_bench"
TICKS = os.sysconf("SC_CLK_TCK")


def _children_cpu(exclude: set[int]) -> float:
    """CPU seconds (user + system) of this process's living child processes."""
    total = 0.0
    me = os.getpid()
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit() or int(entry.name) in exclude:
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == me:  # ppid
            total += (int(fields[11]) + int(fields[12])) / TICKS
    return total


class _Clips:
    """The clips one after another as one source, stamped on one clock at 30 frames/s."""

    live = False

    def __init__(self, paths: list[Path]) -> None:
        from tracker.camera.sources import VideoSource

        self.sources = [VideoSource(p) for p in paths]
        self.fps = self.sources[0].fps
        import cv2

        self.frames_total = sum(int(s._capture.get(cv2.CAP_PROP_FRAME_COUNT)) for s in self.sources)

    def frames(self):
        from tracker.camera.sources import Frame

        index = 0
        for source in self.sources:
            for frame in source.frames():
                yield Frame(index / self.fps, frame.image, index, frame.decode_s)
                index += 1

    def close(self) -> None:
        for source in self.sources:
            source.close()


async def _chain(backend_name: str, clips: list[Path]) -> dict:
    from service.main import serving
    from service.settings import ServiceSettings
    from service.testing import loopback_endpoint
    from sim.testing import free_udp_port
    from tracker.camera.backends import BackendOptions, make_backend
    from tracker.track_cmd import TrackSettings, track

    port = free_udp_port()
    sim = subprocess.Popen(
        [sys.executable, "-m", "sim", "--base-port", str(port)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        preexec_fn=lambda: os.sched_setaffinity(0, set(range(os.cpu_count() or 1))),
    )
    endpoint = loopback_endpoint()
    settings = ServiceSettings(
        port=0,
        drone_url=f"udpin://127.0.0.1:{port}",
        zenoh_listen=[endpoint],
        gesture_control=True,
    )
    try:
        async with serving(settings) as (service, _):
            await service.drone.wait_connected(30.0)
            service.gate.take_control("pilot")
            choice = make_backend(backend_name, BackendOptions())
            source = _Clips(clips)
            track_settings = TrackSettings(
                video="clips",
                backend=backend_name,
                user="pilot",
                connect=(endpoint,),
                wait=10,
                publish_view=5.0,  # as `pantomime live` sends the console its camera view
            )
            result: dict = {}

            def run() -> None:
                result["summary"] = track(track_settings, source=source, backend=choice)

            await asyncio.sleep(1.0)  # the link settles before the clock starts
            exclude = {sim.pid}
            wall0, cpu0 = time.perf_counter(), time.process_time() + _children_cpu(exclude)
            thread = threading.Thread(target=run)
            thread.start()
            while thread.is_alive():
                await asyncio.sleep(0.1)
                cpu_children = _children_cpu(exclude)  # the worker is gone once it ends
                if thread.is_alive():
                    result["children"] = cpu_children
            wall = time.perf_counter() - wall0
            cpu = time.process_time() + result.get("children", 0.0) - cpu0
            metrics = service.metrics()
            commands = len(service.drone.commands)
    finally:
        sim.terminate()
        sim.wait(timeout=10)
    summary = result["summary"]
    return {
        "frames": summary.frames,
        "frames_total": source.frames_total,
        "wall": wall,
        "cpu": cpu,
        "received": metrics["frames_in"],
        "decisions": metrics["decisions"],
        "commands": commands,
        "fps": summary.frames / wall,
    }


def measure(quick: bool = False) -> list[dict]:
    from tracker.camera.backends import blazepose_installed
    from tracker.camera.evaluation import ASL_HELD_OUT

    command = f"{COMMAND} --quick" if quick else COMMAND
    folder = VIDEO / "intel_asl_gestures"
    if not folder.is_dir():
        return [_row("shared video data", "absent", "", command)]
    import cv2

    cv2.setNumThreads(1)
    core = max(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {core})
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    clips = [folder / f"{c}.mkv" for c in (ASL_HELD_OUT[:4] if quick else ASL_HELD_OUT)]
    rows = [_row(f"pinned to CPU core (load average before: {load})", core, "", command)]
    results = {}
    for name in ("thesis", "blazepose"):
        if name == "blazepose" and not blazepose_installed():
            rows.append(_row(f"{name}: not run", "BlazePose not installed", "", command))
            continue
        r = results[name] = asyncio.run(_chain(name, clips))
        share = r["cpu"] / r["wall"]
        free = " - half the core free" if share <= 0.5 else ""
        rows += [
            _row(
                f"{name}: the chain's share of one core at 30 frames/s ({r['frames']} of "
                f"{r['frames_total']} frames tracked in {r['wall']:.1f} s, {r['fps']:.1f} fps; "
                f"{r['received']} received by the service, {r['decisions']} decisions, "
                f"{r['commands']} MAVLink commands){free}",
                f"{100 * share:.0f}",
                "% of a core",
                command,
            ),
            _row(f"{name}: chain CPU per frame", 1000 * r["cpu"] / r["frames"], "ms", command),
        ]
    if len(results) == 2:
        ratio = (results["blazepose"]["cpu"] / results["blazepose"]["frames"]) / (
            results["thesis"]["cpu"] / results["thesis"]["frames"]
        )
        rows.append(_row("blazepose chain / thesis chain, CPU per frame", ratio, "x", command))
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    rows.append(_row(f"load average after (of {os.cpu_count()} cores)", load, "", command))
    return rows


if __name__ == "__main__":
    from bench import script

    raise SystemExit(script(measure, __doc__))
