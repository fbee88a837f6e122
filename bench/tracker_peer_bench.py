"""The thesis backend against itself at another commit, in the same run: the cost of a change.

The machine is shared, so an absolute frame rate moves with the load (the same code
measured 124 and 64 frames/s on different days); the ratio of two versions run
alternately, in one process pinned to one core, on the same frames, is what a change
costs. The other version's ``tracker``, ``recogniser`` and ``contract`` are taken from git
(``git archive``) into a temporary folder and imported from there.

Both run the 11 held-out ``intel_asl_gestures`` clips (640x480), twice each, alternating,
decoded beforehand; a fresh backend per clip; CPU time of this process (one thread).

Run: ``python -m bench.tracker_peer_bench [--against REV]`` (default: the commit before
issue 17's gating, ``4decfd0``).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from .tracker_bench import REPO, VIDEO, _row

COMMAND = "python -m bench.tracker_peer_bench"
BEFORE_GATING = "4decfd0"
PACKAGES = ("tracker", "recogniser", "contract")


def _load(root: Path):
    """``make_backend`` and ``track_frame`` imported from the packages under ``root``."""
    for name in [m for m in sys.modules if m.split(".")[0] in PACKAGES]:
        del sys.modules[name]
    sys.path.insert(0, str(root))
    try:
        from tracker.camera.backends import make_backend
        from tracker.camera.pipeline import track_frame
        from tracker.camera.sources import Frame
    finally:
        sys.path.pop(0)
    return make_backend, track_frame, Frame


def measure(quick: bool = False, against: str = BEFORE_GATING) -> list[dict]:
    import cv2

    from tracker.camera.evaluation import ASL_HELD_OUT

    command = f"{COMMAND} --against {against}"
    if not VIDEO.is_dir():
        return [_row("shared video data", "absent", "", command)]
    cv2.setNumThreads(1)
    os.sched_setaffinity(0, {max(os.sched_getaffinity(0))})
    frames = {}
    for clip in ASL_HELD_OUT:
        capture = cv2.VideoCapture(str(VIDEO / "intel_asl_gestures" / f"{clip}.mkv"))
        frames[clip] = []
        ok, image = capture.read()
        while ok:
            frames[clip].append(image)
            ok, image = capture.read()
        capture.release()
    with tempfile.TemporaryDirectory() as folder:
        archive = subprocess.run(
            ["git", "-C", str(REPO), "archive", against, *PACKAGES],
            capture_output=True,
            check=True,
        ).stdout
        subprocess.run(["tar", "-x", "-C", folder], input=archive, check=True)
        versions = {against: _load(Path(folder)), "this tree": _load(REPO)}
        load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
        cpu = dict.fromkeys(versions, 0.0)
        count = dict.fromkeys(versions, 0)
        for _ in range(1 if quick else 2):
            for name, (make_backend, track_frame, frame_type) in versions.items():
                for images in frames.values():
                    backend = make_backend("thesis").backend
                    started = time.process_time()
                    for i, image in enumerate(images):
                        track_frame(frame_type(i / 30, image, i), backend)
                    cpu[name] += time.process_time() - started
                    count[name] += len(images)
    rows = [_row(f"load average during the run (of {os.cpu_count()} cores)", load, "", command)]
    for name in versions:
        rows.append(
            _row(
                f"thesis backend at {name}: 640x480, one core ({count[name]} frames, CPU time)",
                count[name] / cpu[name],
                "fps",
                command,
            )
        )
    ratio = (cpu["this tree"] / count["this tree"]) / (cpu[against] / count[against])
    rows.append(_row(f"CPU per frame, this tree / {against}", ratio, "x", command))
    return rows


if __name__ == "__main__":
    from bench import table

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--against", default=BEFORE_GATING)
    args = parser.parse_args()
    print(table(measure(args.quick, args.against)), flush=True)
