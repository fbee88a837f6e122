"""How long a real tracker falls silent: the service's stall limit set from what trackers do.

The service hovers a flying drone when its pilot's stream has sent no frame for ``stall_s``
(1 s). A camera tracker publishes one frame for every frame it grabs, tracked or not (a
frame with nobody tracked has every joint null), so its stream falls silent only when it
falls behind or stops. This runs ``pantomime track`` (:func:`tracker.track_cmd.track`) on
real clips at their own frame rate (speed 1, as a camera would give them), with each
camera backend that runs here, and times every frame's arrival at a subscriber on the same
Zenoh session: the longest silence, the 99.9th percentile and the median interval.

    python -m bench.stall_bench
"""

from __future__ import annotations

import argparse
import threading
import time
from pathlib import Path

import numpy as np

COMMAND = "python -m bench.stall_bench"
CLIPS = (
    "slp_pose_signing/SOUP.mp4",
    "slp_pose_signing/FOOTBALL.mp4",
    "tfjs_pose_squats/pose_squats.mp4",
    "intel_asl_gestures/thanks.mkv",
)
BACKENDS = ("thesis", "flat")


def silences(video: Path, backend: str) -> np.ndarray:
    """Seconds between consecutive frames' arrivals, tracking ``video`` in real time."""
    import zenoh

    from contract import keys
    from contract.session import make_config
    from tracker.track_cmd import TrackSettings, track

    arrivals: list[float] = []
    lock = threading.Lock()
    user = f"stall-{backend}"
    with zenoh.open(make_config("peer")) as session:

        def arrived(_sample) -> None:
            with lock:
                arrivals.append(time.monotonic())

        subscriber = session.declare_subscriber(keys.joints(user), arrived)
        try:
            settings = TrackSettings(video=str(video), backend=backend, user=user, wait=2.0)
            track(settings, session=session)
        finally:
            subscriber.undeclare()
    return np.diff(np.asarray(arrivals))


def measure(quick: bool = False) -> list[dict]:
    from bench.tracker_bench import VIDEO

    rows = []
    for backend in BACKENDS:
        gaps = []
        for clip in CLIPS[:2] if quick else CLIPS:
            if (VIDEO / clip).exists():
                gaps.append(silences(VIDEO / clip, backend))
        if not gaps:
            continue
        every = np.concatenate(gaps)
        name = f"{backend} ({len(gaps)} clips, {every.size + len(gaps)} frames, real time)"
        for quantity, value in (
            ("longest silence between two published frames", every.max()),
            ("99.9th percentile interval", np.percentile(every, 99.9)),
            ("median interval", np.median(every)),
        ):
            rows.append(
                {
                    "quantity": f"camera tracker, {name}: {quantity}",
                    "value": f"{value * 1000:.0f}",
                    "unit": "ms",
                    "command": COMMAND,
                }
            )
    return rows


def main() -> int:
    from bench import table

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    print(table(measure(args.quick)), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
