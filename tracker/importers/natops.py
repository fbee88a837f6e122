"""NATOPS aircraft-handling signals, UEA/UCR multivariate archive version (``.ts``).

Format
------
sktime/UEA ``.ts``: ``#`` comment lines (here naming the 24 dimensions and the 6 classes),
``@key value`` header lines, then after ``@data`` one line per case: 24 dimensions
separated by ``:``, each 51 comma-separated values, then ``:<class>``. The dimensions are
x, y, z of hand tip left, hand tip right, elbow left, elbow right, wrist left, wrist right,
thumb left, thumb right, in that order. Classes ``1.0``..``6.0`` are named in the comments
("I have command", "All clear", "Not clear", "Spread wings", "Fold wings", "Lock wings").

Choices
-------
* Hand tip -> ``hand_*``, wrist -> ``wrist_*``, elbow -> ``elbow_*``; the thumbs have no
  canonical joint and are dropped (:func:`load_natops_array` keeps all 24 dimensions).
* The values are z-normalised by the archive and the sensor frame is not documented, so
  they are **not** metres in the canonical frame: axes and left/right are kept as they
  are. Use these tracks for shape and classification, not for body geometry.
* The archive resamples every case to 51 frames and drops the timing. Times are frame
  indices at a nominal :data:`FRAME_RATE` of 20 Hz (the original NATOPS capture rate),
  which gives 2.5 s per case; only the order of the frames is real.
* There are no subject ids. Each track's ``source`` is ``"<file>#<case index>"``.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from recogniser.joints import JOINTS
from recogniser.track import JointTrack, RecordingError

N_DIMENSIONS = 24
FRAME_RATE = 20.0
"""Nominal frames per second given to the resampled cases (not measured)."""

# Dimension triplets (x, y, z) in file order -> canonical joint; None = dropped.
_TRIPLETS = (
    "hand_left",
    "hand_right",
    "elbow_left",
    "elbow_right",
    "wrist_left",
    "wrist_right",
    None,  # thumb left
    None,  # thumb right
)
_CLASS_COMMENT = re.compile(r"^#\s*(\d+)\s*:\s*(.+?)\s*$")


def load_natops_array(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """The raw cases, in the aeon collection shape, for classifier benchmarks.

    Returns
    -------
    X : array (n_cases, 24, 51)
        All 24 dimensions in file order.
    y : array (n_cases,) of str
        Class names from the file's comments (the raw label if a class is not named).
    """
    where = str(path)
    names: dict[int, str] = {}
    cases: list[np.ndarray] = []
    labels: list[str] = []
    in_data = False
    try:
        with open(path, encoding="utf-8", errors="replace") as stream:
            lines = stream.read().splitlines()
    except FileNotFoundError:
        raise RecordingError("does not exist", where) from None
    for line_no, raw in enumerate(lines, start=1):
        line = raw.strip()
        if not line:
            continue
        if not in_data:
            match = _CLASS_COMMENT.match(line)
            if match:
                names[int(match.group(1))] = match.group(2)
            in_data = line.lower() == "@data"
            continue
        *dimensions, label = line.split(":")
        cases.append(_parse_case(dimensions, where, len(cases), line_no))
        labels.append(_class_name(label.strip(), names))
    if not cases:
        raise RecordingError("has no '@data' section with cases", where)
    lengths = {case.shape[1] for case in cases}
    if len(lengths) != 1:
        raise RecordingError(f"cases have different lengths {sorted(lengths)}", where)
    return np.stack(cases), np.array(labels)


def load_natops(path: str | Path) -> list[JointTrack]:
    """One labelled track per case, joints hand, wrist and elbow left/right.

    See the module notes: values are z-scores in an undocumented frame, times nominal.
    """
    X, y = load_natops_array(path)
    n_cases, _, length = X.shape
    # (n, 24, T) -> (n, T, 8 triplets, 3)
    triplets = X.reshape(n_cases, len(_TRIPLETS), 3, length).transpose(0, 3, 1, 2)
    joints = [j for j in JOINTS if j in _TRIPLETS]
    columns = [_TRIPLETS.index(j) for j in joints]
    times = np.arange(length) / FRAME_RATE
    return [
        JointTrack(
            times,
            triplets[i][:, columns, :],
            tuple(joints),
            label=str(y[i]),
            source=f"{path}#{i}",
        )
        for i in range(n_cases)
    ]


def _parse_case(dimensions: list[str], where: str, case: int, line_no: int) -> np.ndarray:
    # A case is not a frame, so the case index goes into the message rather than ``frame``.
    if len(dimensions) != N_DIMENSIONS:
        raise RecordingError(
            f"case {case} (line {line_no}) has {len(dimensions)} dimensions, "
            f"expected {N_DIMENSIONS}",
            where,
        )
    try:
        series = [[float(v) for v in d.split(",")] for d in dimensions]
    except ValueError as exc:
        raise RecordingError(f"case {case} (line {line_no}): {exc}", where) from None
    if len({len(s) for s in series}) != 1:
        raise RecordingError(
            f"case {case} (line {line_no}): dimensions have different lengths", where
        )
    values = np.array(series)
    if not np.isfinite(values).all():
        frame = int(np.argmax(~np.isfinite(values).all(axis=0)))
        raise RecordingError(f"case {case} (line {line_no}): value is not finite", where, frame)
    return values


def _class_name(label: str, names: dict[int, str]) -> str:
    try:
        number = float(label)
    except ValueError:
        return label
    return names.get(int(number), label) if number.is_integer() else label
