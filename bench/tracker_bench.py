"""The camera tracker's backends on real video, in one run: speed, 2D accuracy, false commands.

Backends: ``thesis`` (the front end and :mod:`tracker.thesis`'s pose model; until that is
installed, the front end and the flat stand-in, as ``pantomime track`` falls back),
``flat`` (front end + :class:`~tracker.camera.flat_pose.FlatPoseEstimator`) and
``blazepose`` (MediaPipe in its own environment; skipped, saying so, without it).
The process is pinned to one CPU core (the BlazePose worker inherits the pin, so its model
and our process share that core, as they would on a one-core budget) and OpenCV to one
thread.

* **Speed**: the held-out ``intel_asl_gestures`` clips (640x480 webcam, 30 fps). Other
  people's jobs share this machine, so speed is measured in **CPU time**: the frames per
  second one core of our own would give are ``1 / (CPU seconds per frame)``, where the
  CPU seconds are this process's (``time.process_time``) plus, for BlazePose, what its
  worker reports for each frame (all its threads). Stages are CPU milliseconds per frame
  (``time.thread_time``): decode; face; skin (downscale, MOG2 foreground, Lab,
  back-projection); hands (blobs and assignment); pose (the estimator, or BlazePose's
  worker). The wall-clock rate on the loaded machine and the load average are reported
  beside them.
* **2D error**: ``jhmdb_goalkeeper_catch`` (320x240, human-annotated): per joint mean px
  (over frames where the joint is reported), coverage and PCK@0.2 of the torso diameter
  (:mod:`tracker.camera.evaluation`). The goalkeeper's face is ~15 px high, below the Haar
  cascade's 20 px window: the front end runs here with ``min_face=12`` (the full-frame
  search upscaled 2x), the only setting that lets it see the face at all.
* **End to end**: every clip of a dataset tracked, the joint frames strung into one stream
  (as a person signing word after word) and fed to the recogniser trained on the synthetic
  robot library (:func:`service.library.train`). Nobody mimes a quadrotor in these clips,
  so every behaviour emitted is a false command. ``intel_asl_gestures`` is reported on
  its tuning and held-out clips (:data:`tracker.camera.evaluation.ASL_HELD_OUT`).
* **Overlays**: PNGs under ``out/tracker_bench/`` (not committed), to look at.

Run: ``python -m bench.tracker_bench [--quick]`` (``--quick``: three clips per set).
"""

from __future__ import annotations

import os
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tracker.camera.evaluation import ASL_HELD_OUT, ASL_TUNING, compare_2d, read_jhmdb

COMMAND = "python -m bench.tracker_bench"
REPO = Path(__file__).resolve().parent.parent
VIDEO = Path(os.environ.get("PANTOMIME_SHARED_DATA", REPO.parent / "shared" / "data")) / "video"
OUT = REPO / "out" / "tracker_bench"
STAGES = ("decode", "face", "skin", "hands", "pose")
JHMDB = VIDEO / "jhmdb_goalkeeper_catch"
SIGNING = ("test_video.mp4", "SOUP.mp4", "FOOTBALL.mp4", "sample_video.mp4")


@dataclass(frozen=True)
class Run:
    """One clip through one backend."""

    tracked: list
    seconds: float  # wall
    fps: float  # the clip's
    cpu: float  # CPU seconds, this process + the BlazePose worker


def _row(quantity: str, value, unit: str, command: str) -> dict:
    if isinstance(value, float):
        value = round(value, 2) if np.isfinite(value) else "n/a"
    return {"quantity": quantity, "value": value, "unit": unit, "command": command}


def _pin_one_core() -> int:
    import cv2

    cv2.setNumThreads(1)
    core = max(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {core})
    return core


def _backend(name: str, min_face: float | None = None, clock=time.thread_time, model: str = "full"):
    """The named backend, and a note when it is not what the name says (or None: absent)."""
    from tracker.camera.backends import BackendOptions, BackendUnavailable, make_backend
    from tracker.camera.face import FaceDetector, FaceTracker
    from tracker.camera.front_end import FrontEnd

    try:
        choice = make_backend(name, BackendOptions(blazepose_model=model))
    except BackendUnavailable as error:
        return None, str(error).splitlines()[0]
    backend = choice.backend
    if hasattr(backend, "front_end"):
        face = FaceTracker(FaceDetector(min_face=min_face)) if min_face is not None else None
        backend.front_end = FrontEnd(face, clock=clock)
    return backend, choice.note


def _track(backend, path: Path) -> Run:
    """Every frame of ``path`` through a reset ``backend``: (tracked frames, wall seconds,
    fps, CPU seconds of this process and the BlazePose worker)."""
    from tracker.camera.pipeline import track_frame
    from tracker.camera.sources import VideoSource

    backend.reset()
    source = VideoSource(path, clock=time.thread_time)
    started, cpu_started = time.perf_counter(), time.process_time()
    tracked = [track_frame(frame, backend) for frame in source.frames()]
    seconds, cpu = time.perf_counter() - started, time.process_time() - cpu_started
    source.close()
    cpu += sum(t.timings.get("pose_worker_cpu", 0.0) for t in tracked)
    return Run(tracked, seconds, source.fps, cpu)


def _stream(runs) -> object:
    """The clips' poses one after another on one clock (a frame period between clips)."""
    from recogniser.joints import JOINTS
    from recogniser.track import JointTrack

    times, positions, start = [], [], 0.0
    for tracked, fps in runs:
        for t in tracked:
            times.append(start + t.frame.stamp)
            positions.append(t.pose.joints)
        start = times[-1] + 1.0 / fps
    return JointTrack(np.asarray(times), np.asarray(positions), JOINTS, source="tracker_bench")


def _false_commands(track, model, config) -> tuple[int, float, str, str]:
    """Commands emitted, minutes, the windows' outcomes (share classified, top reasons not
    to), and which behaviours were emitted."""
    from recogniser.streaming import run_stream
    from recogniser.types import NO_GESTURE, Reason

    decisions, _ = run_stream(track, model, config)
    emitted = [d.behaviour for d in decisions if d.changed and d.behaviour != NO_GESTURE]
    reasons = Counter(
        "classified" if d.reason is Reason.CLASSIFIED else str(d.reason) for d in decisions
    )
    total = max(sum(reasons.values()), 1)
    outcome = ", ".join(f"{r} {n / total:.0%}" for r, n in reasons.most_common(3))
    minutes = (track.times[-1] - track.times[0]) / 60.0
    return len(emitted), minutes, outcome, ", ".join(sorted(set(emitted))) or "none"


def _save_overlays(name: str, clip: str, tracked, indices) -> None:
    import cv2

    from tracker.camera.overlay import draw_overlay

    tiles = []
    for i in indices:
        if i < len(tracked) and tracked[i].frame.image is not None:
            t = tracked[i]
            image = draw_overlay(t.frame.image, t.pose, t.front, name)
            scale = 360 / image.shape[0]
            tiles.append(cv2.resize(image, None, fx=scale, fy=scale))
    if tiles:
        OUT.mkdir(parents=True, exist_ok=True)
        cv2.imwrite(str(OUT / f"{name.split()[0]}_{clip}.png"), np.hstack(tiles))


def _speed_rows(name: str, runs: list[Run], command: str) -> list[dict]:
    frames = sum(len(r.tracked) for r in runs)
    wall = sum(r.seconds for r in runs)
    cpu = sum(r.cpu for r in runs)
    totals: dict[str, float] = {}
    for run in runs:
        for t in run.tracked:
            for stage, seconds in t.timings.items():
                totals[stage] = totals.get(stage, 0.0) + seconds
    if "pose_worker_cpu" in totals:  # BlazePose: the model's CPU time is the worker's
        totals["pose"] = totals.pop("pose_worker_cpu")
    rows = [
        _row(
            f"{name}: whole pipeline, 640x480, one core ({frames} frames; from CPU time)",
            frames / cpu,
            "fps",
            command,
        ),
        _row(f"{name}: CPU time per frame", 1000 * cpu / frames, "ms", command),
        _row(f"{name}: wall-clock rate on the shared machine", frames / wall, "fps", command),
    ]
    rows += [
        _row(f"{name}: stage {stage} (CPU)", 1000 * totals[stage] / frames, "ms/frame", command)
        for stage in STAGES
        if totals.get(stage, 0.0) > 0
    ]
    return rows


def _accuracy_rows(name: str, tracked, annotated, command: str) -> list[dict]:
    scores = compare_2d(np.array([t.pose.pixels for t in tracked]), annotated)
    rows = []
    for joint, s in scores.items():
        label = "all compared joints" if joint == "all" else joint
        rows.append(
            _row(
                f"{name}: JHMDB 2D error, {label} (reported in {s['coverage']:.0%} of frames; "
                f"PCK@0.2 {s['pck']:.2f})",
                s["mean_px"],
                "px",
                command,
            )
        )
    arms = (
        "shoulder_left",
        "shoulder_right",
        "elbow_left",
        "elbow_right",
        "wrist_left",
        "wrist_right",
    )
    errors = [scores[j]["mean_px"] * scores[j]["coverage"] for j in arms]
    weights = [scores[j]["coverage"] for j in arms]
    if sum(weights) > 0:
        rows.append(
            _row(
                f"{name}: JHMDB 2D error, shoulders+elbows+wrists (the issue's 17.9 px measure)",
                float(np.sum(errors) / np.sum(weights)),
                "px",
                command,
            )
        )
    return rows


def measure(quick: bool = False) -> list[dict]:
    """Every number of this benchmark as rows (quantity, value, unit, command)."""
    from service.library import train

    command = f"{COMMAND} --quick" if quick else COMMAND
    if not VIDEO.is_dir():
        return [_row("shared video data", "absent", "", command)]
    core = _pin_one_core()
    model, config = train()
    asl = VIDEO / "intel_asl_gestures"
    held_out = ASL_HELD_OUT[:3] if quick else ASL_HELD_OUT
    tuning = ASL_TUNING[:3] if quick else ASL_TUNING
    signing = SIGNING[:2] if quick else SIGNING
    annotated = read_jhmdb(JHMDB / "joint_positions.mat")
    jhmdb_clip = next(JHMDB.glob("*.avi"))
    load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
    rows = [
        _row(f"pinned to CPU core (of {os.cpu_count()}; load average {load})", core, "", command)
    ]
    for name in ("thesis", "flat", "blazepose"):
        backend, note = _backend(name)
        if backend is None:
            rows.append(_row(f"{name}: not run", note, "", command))
            continue
        if name == "blazepose":
            name = "blazepose --model full"
        if note:
            rows.append(_row(f"{name}: note", note, "", command))
        try:
            _track(backend, asl / f"{held_out[0]}.mkv")  # warm up: caches, cascade, worker
            runs = {clip: _track(backend, asl / f"{clip}.mkv") for clip in (*held_out, *tuning)}
            rows += _speed_rows(name, [runs[c] for c in held_out], command)
            for clip in ("again", "hungry"):
                if clip in runs:
                    _save_overlays(name, clip, runs[clip].tracked, (15, 35, 55))
            sets = {
                "intel_asl_gestures held-out": [runs[c] for c in held_out],
                "intel_asl_gestures tuning": [runs[c] for c in tuning],
                "slp_pose_signing": [
                    _track(backend, VIDEO / "slp_pose_signing" / c) for c in signing
                ],
                "tfjs_pose_squats": [
                    _track(backend, VIDEO / "tfjs_pose_squats" / "pose_squats.mp4")
                ],
            }
            _save_overlays(name, "signing", sets["slp_pose_signing"][0].tracked, (10, 30, 50))
            _save_overlays(name, "squats", sets["tfjs_pose_squats"][0].tracked, (5, 25, 45))
            for label, clips in sets.items():
                track = _stream([(r.tracked, r.fps) for r in clips])
                count, minutes, outcome, which = _false_commands(track, model, config)
                tracked = float(np.mean([t.pose.tracked for r in clips for t in r.tracked]))
                rows.append(
                    _row(
                        f"{name}: false commands, {label} ({len(clips)} clips, {minutes:.2f} min, "
                        f"person tracked in {tracked:.0%} of frames; windows: {outcome}; "
                        f"{count} commands: {which})",
                        count / minutes if minutes > 0 else float("nan"),
                        "commands/min",
                        command,
                    )
                )
            if not name.startswith("blazepose"):
                backend.close()
                backend, _ = _backend(name, min_face=12.0)
            jhmdb_run = _track(backend, jhmdb_clip)
            _save_overlays(name, "jhmdb", jhmdb_run.tracked, (5, 20, 35))
            rows += _accuracy_rows(name, jhmdb_run.tracked, annotated, command)
        finally:
            backend.close()
    for model in ("lite", "heavy"):  # BlazePose's other landmark models (--model): speed only
        backend, note = _backend("blazepose", model=model)
        if backend is None:
            rows.append(_row(f"blazepose --model {model}: not run", note, "", command))
            continue
        try:
            _track(backend, asl / f"{held_out[0]}.mkv")
            runs_ = [_track(backend, asl / f"{clip}.mkv") for clip in held_out]
            rows += _speed_rows(f"blazepose --model {model}", runs_, command)
        finally:
            backend.close()
    return rows


if __name__ == "__main__":
    from bench import script

    raise SystemExit(script(measure, __doc__))
