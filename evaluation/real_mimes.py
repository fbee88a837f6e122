"""``python -m evaluation.real_mimes``: what the real mimes look like, per take and part.

For each MSR Action3D a09 circle and the LabanotationSuite come-here: the stroke (as
:func:`evaluation.cases.stroke_of` finds it), the fraction of the stroke in which the moving
hand is *active* (raised to ``RecogniserConfig.active_elevation`` arm lengths from its
shoulder, the stream's test, :mod:`recogniser.body_frame`) and the longest such stretch, its
peak speed measured as the stream measures it (:func:`recogniser.window_features.pace`:
displacement over 0.1 s on the path resampled every 0.05 s), its extent along the body's
axes (lateral, up, forward: the shoulder line fixes them) and the plane it moves in (the
body axis of least extent).

These describe data; a limit chosen from them must come from the tuning part only:
``RecogniserConfig.max_speed`` is 1.2 times the fastest tuning take here.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from recogniser.body_frame import body_frame
from recogniser.joints import HANDS
from recogniser.pipeline import RecogniserConfig
from recogniser.resample import resample
from recogniser.track import JointTrack
from recogniser.window_features import SAMPLE_DT, pace
from tracker.importers import CIRCLE_ACTION, load_kinect2, load_msr_action3d

from .cases import COMEHERE, LABANOTATION, stroke_of
from .mimes import shared_data
from .splits import Dataset, part_of

PLANE_OF_LEAST_AXIS = {0: "sagittal", 1: "flat", 2: "frontal"}
"""The plane a path lies in, named by the body axis along which it moves least."""


@dataclass(frozen=True)
class RealMime:
    name: str
    part: str
    stroke: float
    raised_in_stroke: float
    longest_raised: float
    peak_speed: float
    extent: tuple[float, float, float]
    plane: str


def describe(name: str, part: str, track: JointTrack, config: RecogniserConfig) -> RealMime:
    hand, start, end = stroke_of(track)
    frame = body_frame(track.positions, track.joint_names, HANDS, config.min_coverage)
    moving = frame.hands[hand]
    # Body axes: x along the shoulders, y up, z forward (as the stream normalises).
    body = moving.path
    inside = (track.times >= start) & (track.times <= end)
    raised = moving.tracked & (moving.elevation >= config.active_elevation)
    n = round((track.times[-1] - track.times[0]) / SAMPLE_DT) + 1
    even = resample(track.times, body, n)
    extent = np.ptp(body[inside], axis=0)
    return RealMime(
        name=name,
        part=part,
        stroke=end - start,
        raised_in_stroke=float(raised[inside].mean()),
        longest_raised=_longest_run(track.times, raised),
        peak_speed=pace(even, (track.times[-1] - track.times[0]) / (n - 1)).peak_speed,
        extent=(float(extent[0]), float(extent[1]), float(extent[2])),
        plane=PLANE_OF_LEAST_AXIS[int(np.argmin(extent))],
    )


def _longest_run(times: np.ndarray, mask: np.ndarray) -> float:
    """Seconds of the longest stretch of consecutive frames where ``mask`` holds."""
    best, start = 0.0, None
    for k, flag in enumerate(mask):
        if flag and start is None:
            start = k
        if start is not None and (not flag or k == len(mask) - 1):
            last = k if flag else k - 1
            best = max(best, float(times[last] - times[start]))
            start = None
    return best


def real_mimes(data: Path, config: RecogniserConfig) -> list[RealMime]:
    rows = []
    for file in sorted((data / "MSRAction3D").glob("a09_s*_e*_skeleton3D.txt")):
        track = load_msr_action3d(file)
        assert track.label == CIRCLE_ACTION
        part = part_of(Dataset.MSR_ACTION3D, track.subject).value
        rows.append(describe(file.name[:11], part, track, config))
    comehere = load_kinect2(data / LABANOTATION / COMEHERE)
    rows.append(describe("Ges04_comehere", "test", comehere, config))
    return rows


def table(rows: Sequence[RealMime]) -> str:
    lines = [
        "| take | part | stroke (s) | active in stroke | longest active (s) "
        "| peak speed over 0.1 s (m/s) | extent lateral/up/forward (m) | plane |",
        "|" + "---|" * 8,
    ]
    for r in rows:
        extent = "/".join(f"{v:.2f}" for v in r.extent)
        lines.append(
            f"| {r.name} | {r.part} | {r.stroke:.2f} | {100 * r.raised_in_stroke:.0f} % "
            f"| {r.longest_raised:.2f} | {r.peak_speed:.2f} | {extent} | {r.plane} |"
        )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    argparse.ArgumentParser(description=__doc__.splitlines()[0]).parse_args(argv)
    print(table(real_mimes(shared_data(), RecogniserConfig())))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
