"""MSRC-12 Kinect gesture dataset (Fothergill et al., CHI 2012).

Format
------
``P<A>_<B>_<G>[A]_p<NN>.csv`` (here xz-compressed as ``.csv.xz``): space-separated, one
row per frame at ~30 Hz: a timestamp in microseconds, then 20 Kinect v1 joints (order
:data:`~tracker.importers._kinect.KINECT_V1_JOINTS`) x (x, y, z in metres in Kinect
skeleton space, tracking flag 0/1) = 81 values. ``G`` is the gesture (1..12), ``pNN`` the
person. Frames where the whole skeleton is zero mean "no skeleton" (before the person is
found, or when tracking is lost).

The matching ``.tagstream`` has a ``XQPCTick;Tag`` header, then one ``tick;G<n> <name>``
line per gesture instance: an *action point*, the moment a system should fire, not a
segment. A tick becomes the csv's microseconds as ``(tick * 1000 + 49875 / 2) / 49875``
(the official ``load_tagstream.m``).

Choices
-------
* Frames with no skeleton (all 80 joint values zero) are **dropped**, so ``times`` has a
  gap where tracking was lost; in frames that have a skeleton a joint flagged 0 (or at
  exactly 0, 0, 0) becomes ``NaN``. Errors still count frames as data rows of the file.
* Times are the file's microseconds / 1e6, so action points (same origin) fall on them.
* ``label`` is the gesture's name as the tagstreams spell it (``"G4 Goggles"``),
  ``subject`` the person (``"p06"``).
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import NamedTuple

from recogniser.joints import JOINTS
from recogniser.track import JointTrack, RecordingError

from ._kinect import KINECT_V1_JOINTS, V1_TO_CANONICAL, skeleton_to_canonical
from ._table import check_increasing, open_text, read_table

MSRC12_COLUMNS = 1 + 4 * len(KINECT_V1_JOINTS)
"""Values per row of an MSRC-12 csv."""

GESTURES: dict[int, str] = {
    1: "G1 lift outstretched arms",
    2: "G2 Duck",
    3: "G3 Push right",
    4: "G4 Goggles",
    5: "G5 Wind it up",
    6: "G6 Shoot",
    7: "G7 Bow",
    8: "G8 Throw",
    9: "G9 Had enough",
    10: "G10 Change weapon",
    11: "G11 Beat both",
    12: "G12 Kick",
}
"""Gesture number -> label, spelt as in the tagstreams (whitespace collapsed)."""

_NAME = re.compile(r"^P(\d)_(\d)_(\d+)(A?)_(p\d+)\.")
_TICKS_PER_MS = 49875


class ActionPoint(NamedTuple):
    """A tagged moment at which the gesture should be recognised."""

    time: float
    """Seconds, on the same clock as :func:`load_msrc12` times."""
    label: str


def load_msrc12(path: str | Path) -> JointTrack:
    """Load one MSRC-12 sequence (``.csv`` or ``.csv.xz``) as a canonical track.

    Parameters
    ----------
    path : path
        The sequence file, named as in the dataset (the name gives label and subject).

    Returns
    -------
    JointTrack
        The frames that have a skeleton, joints :data:`recogniser.joints.JOINTS`.
    """
    where = str(path)
    table = read_table(path, MSRC12_COLUMNS)
    check_increasing(table[:, 0], where)
    joints = table[:, 1:].reshape(len(table), len(KINECT_V1_JOINTS), 4)
    xyz = joints[..., :3]
    has_skeleton = (joints != 0).any(axis=(1, 2))
    if not has_skeleton.any():
        raise RecordingError("no frame has a skeleton (all joints are zero)", where)
    tracked = (joints[..., 3] != 0) & (xyz != 0).any(axis=2)
    positions = skeleton_to_canonical(xyz, tracked, KINECT_V1_JOINTS, V1_TO_CANONICAL)
    label, subject = _parse_name(Path(path))
    return JointTrack(
        table[has_skeleton, 0] * 1e-6,
        positions[has_skeleton],
        JOINTS,
        label=label,
        subject=subject,
        source=where,
    )


def load_msrc12_action_points(path: str | Path) -> list[ActionPoint]:
    """Read the action points of a sequence.

    Parameters
    ----------
    path : path
        The ``.tagstream`` file, or the sequence file next to it.
    """
    path = _tagstream_path(Path(path))
    where = str(path)
    with open_text(path) as stream:
        lines = [(n, line.strip()) for n, line in enumerate(stream, start=1) if line.strip()]
    if not lines or lines[0][1] != "XQPCTick;Tag":
        raise RecordingError("is not a tagstream (first line must be 'XQPCTick;Tag')", where)
    points = []
    for line_no, line in lines[1:]:
        tick, _, tag = line.partition(";")
        try:
            ticks = int(tick)
        except ValueError:
            raise RecordingError(f"line {line_no}: {tick!r} is not a tick count", where) from None
        if not tag.strip():
            raise RecordingError(f"line {line_no}: the tag has no gesture name", where)
        microseconds = (ticks * 1000 + _TICKS_PER_MS / 2) / _TICKS_PER_MS
        points.append(ActionPoint(microseconds * 1e-6, " ".join(tag.split())))
    return points


def msrc12_instances(
    path: str | Path, *, before: float = 1.0, after: float = 0.5
) -> list[JointTrack]:
    """Cut one labelled track per action point: the frames from ``before`` seconds before
    it to ``after`` seconds after it.

    The action point marks when a gesture should be recognised (near its end), hence the
    longer default lead-in. An action point with no skeleton frame in its window (tracking
    lost) gives no track. Each track's ``source`` is ``"<file>#<action point index>"``.
    """
    track = load_msrc12(path)
    instances = []
    for index, point in enumerate(load_msrc12_action_points(path)):
        keep = (track.times >= point.time - before) & (track.times <= point.time + after)
        if keep.any():
            instances.append(
                JointTrack(
                    track.times[keep],
                    track.positions[keep],
                    track.joint_names,
                    label=point.label,
                    subject=track.subject,
                    source=f"{path}#{index}",
                )
            )
    return instances


def _parse_name(path: Path) -> tuple[str | None, str | None]:
    match = _NAME.match(path.name)
    if match is None:
        return None, None
    return GESTURES.get(int(match.group(3))), match.group(5)


def _tagstream_path(path: Path) -> Path:
    if path.name.endswith(".tagstream"):
        return path
    stem = path.name.removesuffix(".xz").removesuffix(".csv")
    return path.with_name(stem + ".tagstream")
