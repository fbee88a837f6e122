"""Reading the numeric text tables the datasets ship, with errors that say where."""

from __future__ import annotations

import lzma
import math
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from recogniser.track import RecordingError


def open_text(path: str | Path):
    """Open a text file for reading, decompressing ``.xz`` transparently."""
    path = Path(path)
    if not path.is_file():
        raise RecordingError("does not exist", str(path))
    if path.name.endswith(".xz"):
        return lzma.open(path, "rt", encoding="utf-8")
    return open(path, encoding="utf-8")


def read_table(path: str | Path, n_columns: int, sep: str | None = None) -> np.ndarray:
    """Read a table of numbers, one row per line, into an array ``(rows, n_columns)``.

    Blank lines are passed over; one trailing separator per line is allowed (Kinect v2
    exports end every row with a comma). Errors name the file, the 0-based data row as the
    frame, and the line number.

    Parameters
    ----------
    path : path
        The file (``.xz`` is decompressed).
    n_columns : int
        The number of values every row must have.
    sep : str, optional
        The field separator; ``None`` splits on runs of whitespace.
    """
    where = str(path)
    rows = []
    try:
        with open_text(path) as stream:
            for frame, (line_no, fields) in enumerate(_rows(stream, sep)):
                rows.append(_parse(fields, n_columns, where, frame, line_no))
    except (UnicodeDecodeError, lzma.LZMAError, EOFError) as exc:
        raise RecordingError(f"cannot be read as text ({exc})", where) from None
    if not rows:
        raise RecordingError("the file is empty (no data rows)", where)
    return np.array(rows, dtype=float)


def _rows(stream, sep: str | None) -> Iterator[tuple[int, list[str]]]:
    for line_no, line in enumerate(stream, start=1):
        line = line.strip()
        if not line:
            continue
        fields = line.split(sep)
        if sep is not None and fields[-1] == "":
            fields.pop()
        yield line_no, fields


def _parse(fields: list[str], n_columns: int, where: str, frame: int, line_no: int) -> list:
    if len(fields) != n_columns:
        raise RecordingError(
            f"{len(fields)} values on line {line_no}, expected {n_columns}", where, frame
        )
    values = []
    for column, cell in enumerate(fields, start=1):
        try:
            value = float(cell)
        except ValueError:
            raise RecordingError(
                f"column {column} on line {line_no} is {cell.strip()!r}, not a number",
                where,
                frame,
            ) from None
        if not math.isfinite(value):
            raise RecordingError(
                f"column {column} on line {line_no} is {cell.strip()!r}, not a finite number",
                where,
                frame,
            )
        values.append(value)
    return values


def check_increasing(times: np.ndarray, where: str) -> None:
    """Raise unless timestamps increase row by row (the frame is the row in the file)."""
    steps = np.diff(times)
    if (steps <= 0).any():
        frame = int(np.argmax(steps <= 0)) + 1
        raise RecordingError(
            f"timestamps must increase: {float(times[frame - 1])!r} then {float(times[frame])!r}",
            where,
            frame,
        )
