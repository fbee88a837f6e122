"""Pantomime's on-disk format for recorded gestures and behaviour recordings.

A *recording folder* holds one CSV file per :class:`~recogniser.track.JointTrack` and a
human-readable ``manifest.json`` that says what each file is::

    wave_session/
        manifest.json
        0000_wave.csv
        0001_land.csv

``manifest.json``::

    {
      "format": "pantomime-recordings",
      "version": 1,
      "meta": {"operator": "ab", "notes": "free-form, any JSON"},
      "recordings": [
        {"file": "0000_wave.csv", "label": "wave", "subject": "p06", "source": "kinect",
         "joint_names": ["head", "hand_left"], "n_frames": 2}
      ]
    }

Each CSV has a header ``time,<joint>_x,<joint>_y,<joint>_z,...`` (joints in the order of
``joint_names``) and one row per frame: time in seconds, positions in metres in the
canonical frame (:mod:`recogniser.joints`)::

    time,head_x,head_y,head_z,hand_left_x,hand_left_y,hand_left_z
    0.0,0.01,0.62,-2.5,,,
    0.033,0.011,0.621,-2.5,0.2,0.1,-2.3

An empty field is a joint that was not tracked in that frame (``NaN`` in memory); a literal
``nan`` or ``inf`` in a file is an error. Floats are written with :func:`repr` (shortest
string that round-trips), so saving then loading gives back exactly the same numbers.
Every problem with a file is raised as :class:`~recogniser.track.RecordingError` naming
the file, the frame (0-based data row) where there is one, and what is wrong.
"""

from __future__ import annotations

import csv
import json
import math
import re
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from recogniser.joints import KNOWN_JOINTS
from recogniser.track import JointTrack, RecordingError, validate_track

FORMAT = "pantomime-recordings"
VERSION = 1
MANIFEST = "manifest.json"
_AXES = ("x", "y", "z")


def save_recordings(
    folder: str | Path,
    tracks: Iterable[JointTrack],
    meta: dict[str, Any] | None = None,
    *,
    overwrite: bool = False,
) -> Path:
    """Write tracks as a recording folder (created if needed).

    Parameters
    ----------
    folder : path
        The recording folder. It must not exist, be empty, or (with ``overwrite=True``) be
        an existing recording folder, whose manifest and CSV files are replaced.
    tracks : iterable of JointTrack
        The recordings, written as ``0000_<label>.csv``, ``0001_<label>.csv``...
    meta : dict, optional
        Free-form JSON-serialisable information about the whole folder (who, when, setup),
        stored as the manifest's ``meta``; read it back with :func:`load_manifest`.
    overwrite : bool
        Replace an existing recording folder. A non-empty folder without a manifest is never
        written into, so a mistyped path cannot clobber unrelated files.

    Returns
    -------
    Path
        The folder.
    """
    folder = Path(folder)
    meta = {} if meta is None else dict(meta)
    # Fail on unserialisable metadata before anything touches the disk.
    json.dumps(meta, allow_nan=False)
    _prepare_folder(folder, overwrite)

    entries = []
    for index, track in enumerate(tracks):
        name = f"{index:04d}{_slug(track.label)}.csv"
        _write_csv(folder / name, track)
        entries.append(
            {
                "file": name,
                "label": track.label,
                "subject": track.subject,
                "source": track.source,
                "joint_names": list(track.joint_names),
                "n_frames": track.n_frames,
            }
        )
    manifest = {"format": FORMAT, "version": VERSION, "meta": meta, "recordings": entries}
    # The manifest goes last: a folder left half-written by a crash has none and so cannot
    # be mistaken for a complete recording.
    with open(folder / MANIFEST, "w", encoding="utf-8") as out:
        json.dump(manifest, out, indent=2, allow_nan=False)
        out.write("\n")
    return folder


def load_manifest(folder: str | Path) -> dict[str, Any]:
    """Read and check a recording folder's ``manifest.json``.

    Returns
    -------
    dict
        ``format``, ``version``, ``meta`` (the free-form dict given to
        :func:`save_recordings`) and ``recordings`` (one entry per CSV file).
    """
    path = Path(folder) / MANIFEST
    if not path.is_file():
        raise RecordingError(f"no {MANIFEST}: this is not a recording folder", str(folder))
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as exc:
        raise RecordingError(f"is not valid JSON ({exc})", str(path)) from None
    except UnicodeDecodeError as exc:
        raise RecordingError(f"is not UTF-8 text ({exc})", str(path)) from None
    if not isinstance(manifest, dict) or manifest.get("format") != FORMAT:
        raise RecordingError(f"is not a {FORMAT!r} manifest (no matching 'format')", str(path))
    if manifest.get("version") != VERSION:
        raise RecordingError(
            f"format version {manifest.get('version')!r} is not supported (expected {VERSION})",
            str(path),
        )
    if not isinstance(manifest.get("meta", {}), dict):
        raise RecordingError("'meta' must be an object", str(path))
    entries = manifest.get("recordings")
    if not isinstance(entries, list):
        raise RecordingError("'recordings' must be a list", str(path))
    for index, entry in enumerate(entries):
        _check_entry(entry, index, path)
    manifest.setdefault("meta", {})
    return manifest


def iter_recordings(folder: str | Path) -> Iterator[JointTrack]:
    """Yield the tracks of a recording folder one at a time, in manifest order."""
    folder = Path(folder)
    for entry in load_manifest(folder)["recordings"]:
        yield _read_csv(folder / entry["file"], entry)


def load_recordings(folder: str | Path) -> list[JointTrack]:
    """All tracks of a recording folder, in manifest order."""
    return list(iter_recordings(folder))


def load_recording(path: str | Path) -> JointTrack:
    """One recording: a recording CSV, or a recording folder that holds exactly one.

    A CSV listed in its folder's manifest gets the manifest's label, subject and source; a
    CSV on its own gets no label or subject and its own path as source.
    """
    path = Path(path)
    if path.is_dir():
        tracks = load_recordings(path)
        if len(tracks) != 1:
            raise RecordingError(
                f"holds {len(tracks)} recordings, not one; use load_recordings", str(path)
            )
        return tracks[0]
    if (path.parent / MANIFEST).is_file():
        for entry in load_manifest(path.parent)["recordings"]:
            if entry["file"] == path.name:
                return _read_csv(path, entry)
    return _read_csv(path, None)


def _prepare_folder(folder: Path, overwrite: bool) -> None:
    if folder.exists() and not folder.is_dir():
        raise FileExistsError(f"{folder}: exists and is not a folder")
    if folder.is_dir() and any(folder.iterdir()):
        if not (folder / MANIFEST).exists():
            raise FileExistsError(
                f"{folder}: not empty and not a recording folder (no {MANIFEST}); "
                "refusing to write into it"
            )
        if not overwrite:
            raise FileExistsError(
                f"{folder}: already holds recordings; pass overwrite=True to replace them"
            )
        # Only what this format writes is removed; anything else a person put there stays.
        (folder / MANIFEST).unlink()
        for old in folder.glob("*.csv"):
            old.unlink()
    folder.mkdir(parents=True, exist_ok=True)


def _slug(label: str | None) -> str:
    """A file-name-safe form of a label (``"Spread wings"`` -> ``"_spread_wings"``)."""
    if not label:
        return ""
    slug = re.sub(r"[^a-z0-9]+", "_", label.lower()).strip("_")[:40]
    return f"_{slug}" if slug else ""


def _header(joint_names: tuple[str, ...]) -> list[str]:
    return ["time", *(f"{joint}_{axis}" for joint in joint_names for axis in _AXES)]


def _write_csv(path: Path, track: JointTrack) -> None:
    flat = track.positions.reshape(track.n_frames, -1).tolist()
    with open(path, "w", encoding="utf-8", newline="") as out:
        writer = csv.writer(out, lineterminator="\n")
        writer.writerow(_header(track.joint_names))
        for time, values in zip(track.times.tolist(), flat, strict=True):
            # NaN is never equal to itself: an untracked joint becomes three empty fields.
            writer.writerow([repr(time), *(repr(v) if v == v else "" for v in values)])


def _read_csv(path: Path, entry: dict[str, Any] | None) -> JointTrack:
    """Parse one recording CSV; ``entry`` is its manifest entry (None for a lone CSV)."""
    where = str(path)
    try:
        with open(path, encoding="utf-8", newline="") as stream:
            rows = list(csv.reader(stream))
    except FileNotFoundError:
        raise RecordingError("the manifest lists this file but it does not exist", where) from None
    except (UnicodeDecodeError, csv.Error) as exc:
        raise RecordingError(f"is not a readable CSV file ({exc})", where) from None
    if not rows:
        raise RecordingError("the file is empty (no header row)", where)
    joint_names = _parse_header(rows[0], where)
    if entry is not None and list(joint_names) != entry["joint_names"]:
        raise RecordingError(
            f"the header's joints {list(joint_names)} differ from the manifest's "
            f"{entry['joint_names']}",
            where,
        )
    data = rows[1:]
    if not data:
        raise RecordingError("the file has a header but no frames", where)
    if entry is not None and len(data) != entry["n_frames"]:
        raise RecordingError(f"{len(data)} frames but the manifest says {entry['n_frames']}", where)
    width = len(rows[0])
    table = np.empty((len(data), width))
    for frame, row in enumerate(data):
        table[frame] = _parse_row(row, width, rows[0], where, frame)
    times = table[:, 0]
    positions = table[:, 1:].reshape(len(data), len(joint_names), 3)
    validate_track(times, positions, joint_names, path=where)
    if entry is None:
        return JointTrack(times, positions, joint_names, source=where)
    return JointTrack(
        times,
        positions,
        joint_names,
        label=entry["label"],
        subject=entry["subject"],
        source=entry["source"],
    )


def _parse_header(header: list[str], where: str) -> tuple[str, ...]:
    if not header or header[0] != "time" or (len(header) - 1) % 3:
        raise RecordingError(
            "the header must be 'time' followed by <joint>_x,<joint>_y,<joint>_z for each "
            f"joint; got {','.join(header)[:200]!r}",
            where,
        )
    names = []
    for start in range(1, len(header), 3):
        joint = header[start].removesuffix("_x")
        expected = [f"{joint}_{axis}" for axis in _AXES]
        if header[start : start + 3] != expected:
            raise RecordingError(
                f"header columns {start + 1}-{start + 3} are {header[start : start + 3]}, "
                f"expected {expected}",
                where,
            )
        if joint not in KNOWN_JOINTS:
            raise RecordingError(
                f"unknown joint {joint!r} in the header; known: {', '.join(sorted(KNOWN_JOINTS))}",
                where,
            )
        names.append(joint)
    return tuple(names)


def _parse_row(
    row: list[str], width: int, header: list[str], where: str, frame: int
) -> list[float]:
    if len(row) != width:
        raise RecordingError(f"{len(row)} fields, expected {width}", where, frame)
    values = []
    for column, cell in enumerate(row):
        if cell == "" and column > 0:
            values.append(math.nan)
            continue
        try:
            value = float(cell)
        except ValueError:
            raise RecordingError(
                f"{header[column]} is {cell!r}, not a number", where, frame
            ) from None
        if not math.isfinite(value):
            raise RecordingError(
                f"{header[column]} is {cell!r}; write an untracked joint as empty fields, "
                "never nan or inf",
                where,
                frame,
            )
        values.append(value)
    return values


def _check_entry(entry: Any, index: int, manifest: Path) -> None:
    """Raise if a manifest entry is malformed (the CSV itself is checked when read)."""
    where = str(manifest)
    if not isinstance(entry, dict):
        raise RecordingError(f"recordings[{index}] must be an object", where)
    file = entry.get("file")
    # A bare file name only: a manifest must not point outside its own folder.
    if not isinstance(file, str) or not file or Path(file).name != file or file in {".", ".."}:
        raise RecordingError(
            f"recordings[{index}].file must be a file name in the folder, got {file!r}", where
        )
    for key in ("label", "subject", "source"):
        if not isinstance(entry.get(key), str | None):
            raise RecordingError(f"recordings[{index}].{key} must be a string or null", where)
    names = entry.get("joint_names")
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise RecordingError(f"recordings[{index}].joint_names must be a list of names", where)
    n_frames = entry.get("n_frames")
    if not isinstance(n_frames, int) or isinstance(n_frames, bool) or n_frames < 1:
        raise RecordingError(f"recordings[{index}].n_frames must be a positive integer", where)
