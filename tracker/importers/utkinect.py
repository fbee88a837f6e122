"""UTKinect-Action3D skeleton joints (Xia, Chen and Aggarwal, CVPR workshops 2012).

Format
------
``joints_sXX_eYY.txt`` (subject ``XX``, session ``YY``): whitespace-separated, one row per
skeleton frame: the frame id, then 20 Kinect v1 joints (order
:data:`~tracker.importers._kinect.KINECT_V1_JOINTS`) x (x, y, z in metres, Kinect skeleton
space) = 61 values. Only frames with a skeleton are stored, so frame ids have gaps. Each
file is one continuous take of ten actions; ``actionLabel.txt`` (and its corrected copy
``actionLabel_modified.txt``) gives, per take, ``action: first_id last_id`` lines, with
``NaN NaN`` for an action that was not performed.

Choices
-------
* Times are ``frame_id / 30`` seconds (the dataset's stated 30 fps), gaps kept.
* Some frame ids **repeat** with different joint values (two skeleton estimates for one
  camera frame). The first row of each id is kept and later ones are dropped, so times
  strictly increase; a frame id that goes *backwards* is an error.
* There are no tracking flags: every stored joint counts as tracked.
* Segments are inclusive frame-id ranges; an action marked ``NaN`` gives no segment.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import NamedTuple

import numpy as np

from recogniser.joints import JOINTS
from recogniser.track import JointTrack, RecordingError

from ._kinect import KINECT_V1_JOINTS, V1_TO_CANONICAL, skeleton_to_canonical
from ._table import open_text, read_table

UTKINECT_COLUMNS = 1 + 3 * len(KINECT_V1_JOINTS)
"""Values per row of a UTKinect joints file."""

FRAME_RATE = 30.0
"""Frames per second that frame ids count (the dataset's readme)."""

_TAKE = re.compile(r"(s\d+_e\d+)")


class Segment(NamedTuple):
    """One action of a take: inclusive frame ids."""

    label: str
    first: int
    last: int


def load_utkinect(path: str | Path) -> JointTrack:
    """Load one UTKinect take (``joints_sXX_eYY.txt``) as an unlabelled canonical track.

    ``subject`` is ``"sXX"`` from the file name; repeated frame ids keep their first row.
    """
    where = str(path)
    table = read_table(path, UTKINECT_COLUMNS)
    ids = table[:, 0]
    steps = np.diff(ids)
    if (steps < 0).any():
        frame = int(np.argmax(steps < 0)) + 1
        raise RecordingError(
            f"frame id goes backwards: {ids[frame - 1]:.0f} then {ids[frame]:.0f}", where, frame
        )
    first_of_id = np.concatenate([[True], steps > 0])
    table = table[first_of_id]
    xyz = table[:, 1:].reshape(len(table), len(KINECT_V1_JOINTS), 3)
    tracked = np.ones(xyz.shape[:2], dtype=bool)
    take = _take(Path(path))
    return JointTrack(
        table[:, 0] / FRAME_RATE,
        skeleton_to_canonical(xyz, tracked, KINECT_V1_JOINTS, V1_TO_CANONICAL),
        JOINTS,
        subject=take.split("_")[0] if take else None,
        source=where,
    )


def load_utkinect_labels(labels_file: str | Path) -> dict[str, list[Segment]]:
    """Parse ``actionLabel(_modified).txt`` into ``{"s01_e01": [Segment, ...], ...}``."""
    where = str(labels_file)
    takes: dict[str, list[Segment]] = {}
    current = None
    with open_text(labels_file) as stream:
        for line_no, raw in enumerate(stream, start=1):
            line = raw.strip()
            if not line:
                continue
            if _TAKE.fullmatch(line):
                current = takes.setdefault(line, [])
                continue
            label, colon, span = line.partition(":")
            bounds = span.split()
            if current is None or not colon or len(bounds) != 2:
                raise RecordingError(
                    f"line {line_no}: expected 'sXX_eYY' or 'action: first last', got {line!r}",
                    where,
                )
            try:
                first, last = (float(b) for b in bounds)
            except ValueError:
                raise RecordingError(
                    f"line {line_no}: {span.strip()!r} are not frame ids", where
                ) from None
            if math.isnan(first) or math.isnan(last):
                continue  # the action was not performed in this take
            if first > last:
                raise RecordingError(f"line {line_no}: segment ends before it starts", where)
            current.append(Segment(label.strip(), int(first), int(last)))
    if not takes:
        raise RecordingError("holds no 'sXX_eYY' take", where)
    return takes


def utkinect_segments(path: str | Path, labels_file: str | Path | None = None) -> list[JointTrack]:
    """The labelled actions of one take, one track per action, in the labels file's order.

    Parameters
    ----------
    path : path
        ``joints_sXX_eYY.txt``.
    labels_file : path, optional
        Defaults to ``actionLabel_modified.txt`` (the corrected labels) next to ``path``.

    Each track's ``source`` is ``"<file>#<label>"``. A segment without any skeleton frame
    in its range gives no track.
    """
    path = Path(path)
    labels_file = path.with_name("actionLabel_modified.txt") if labels_file is None else labels_file
    take = _take(path)
    segments = load_utkinect_labels(labels_file)
    if take not in segments:
        raise RecordingError(f"has no labels for take {take!r} ({path.name})", str(labels_file))
    track = load_utkinect(path)
    ids = np.round(track.times * FRAME_RATE)
    tracks = []
    for segment in segments[take]:
        keep = (ids >= segment.first) & (ids <= segment.last)
        if keep.any():
            tracks.append(
                JointTrack(
                    track.times[keep],
                    track.positions[keep],
                    track.joint_names,
                    label=segment.label,
                    subject=track.subject,
                    source=f"{path}#{segment.label}",
                )
            )
    return tracks


def _take(path: Path) -> str | None:
    match = _TAKE.search(path.name)
    return match.group(1) if match else None
