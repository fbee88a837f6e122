"""``python -m evaluation.real_mimes``: what the real mimes look like, per take and part.

For each MSR Action3D a09 circle and the LabanotationSuite come-here: the stroke (as
:func:`evaluation.cases.stroke_of` finds it), the fraction of the stroke and of a 1.5 s
window in which the moving hand is raised 5 cm above the torso (the stream's gesture-space
test, ``RecogniserConfig.raise_height``), its peak speed measured as the stream measures it
(displacement over 0.2 s), its extent along the body's axes (lateral, up, forward: the
shoulder line fixes them) and the plane it moves in (the body axis of least extent).

These describe data; a limit chosen from them must come from the tuning part only.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from recogniser.normalise import body_yaw, rotate_about_vertical
from recogniser.pipeline import RecogniserConfig
from recogniser.track import JointTrack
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
    relative = track.joint(hand) - track.joint("torso")
    yaw = body_yaw(track.joint("shoulder_left"), track.joint("shoulder_right"))
    # Body axes: x along the shoulders, y up, z forward (as the stream normalises).
    body = rotate_about_vertical(relative, yaw)
    inside = (track.times >= start) & (track.times <= end)
    raised = body[:, 1] >= config.raise_height
    lag = max(1, round(config.speed_baseline * track.frame_rate))
    step = np.linalg.norm(body[lag:] - body[:-lag], axis=1) / (
        track.times[lag:] - track.times[:-lag]
    )
    extent = np.ptp(body[inside], axis=0)
    return RealMime(
        name=name,
        part=part,
        stroke=end - start,
        raised_in_stroke=float(raised[inside].mean()),
        longest_raised=_longest_run(track.times, raised),
        peak_speed=float(step.max()),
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
        "| take | part | stroke (s) | raised in stroke | longest raised (s) "
        "| peak speed over 0.2 s (m/s) | extent lateral/up/forward (m) | plane |",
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
