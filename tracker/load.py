"""Load whatever a user points pantomime at: a recording folder or file, or a dataset file.

The recording format itself is :mod:`contract.recording`; this module adds the dataset
importers of :mod:`tracker.importers` and recognises each file by its structure.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from contract.recording import MANIFEST, load_recording, load_recordings
from recogniser.track import JointTrack, RecordingError


def load_any(path: str | Path) -> list[JointTrack]:
    """Load whatever is at ``path`` into tracks, recognising the format by its structure.

    Understood: a recording folder (with ``manifest.json``), a recording CSV, and the
    dataset files of :mod:`tracker.importers` (MSRC-12 ``.csv``/``.csv.xz``, UTKinect
    ``joints_*.txt``, MSR Action3D ``*_skeleton3D.txt``, NATOPS ``.ts``, Kinect v2 CSV). A
    folder without a manifest gives the tracks of every understood file directly inside it,
    in name order (other files, such as a ``SOURCE.txt`` or MSRC-12 ``.tagstream``, are
    passed over).
    """
    path = Path(path)
    if path.is_dir():
        if (path / MANIFEST).exists():
            return load_recordings(path)
        tracks = []
        for child in sorted(p for p in path.iterdir() if p.is_file()):
            loader = _loader_for(child)
            if loader is not None:
                tracks.extend(loader(child))
        if not tracks:
            raise RecordingError("holds no file that pantomime can read", str(path))
        return tracks
    if not path.is_file():
        raise RecordingError("does not exist", str(path))
    loader = _loader_for(path)
    if loader is None:
        raise RecordingError(
            "is not a format pantomime can read (recording folder or CSV, MSRC-12, "
            "UTKinect, MSR Action3D, NATOPS .ts, Kinect v2 CSV)",
            str(path),
        )
    return loader(path)


def _loader_for(path: Path) -> Callable[[Path], list[JointTrack]] | None:
    """The loader (path -> list of tracks) for a file, or None if it is not understood."""
    # Imported here because the importers are optional conveniences of load_any; the
    # format itself does not depend on them.
    from . import importers

    name = path.name.lower()
    if name.endswith(".ts"):
        return importers.load_natops
    if name.endswith(".csv.xz"):
        return lambda p: [importers.load_msrc12(p)]
    if not name.endswith((".csv", ".txt")):
        return None
    first = _first_line(path)
    if name.endswith(".csv") and first.startswith("time,"):
        return lambda p: [load_recording(p)]
    if name.endswith(".csv") and len(first.rstrip(",").split(",")) == importers.KINECT2_COLUMNS:
        return lambda p: [importers.load_kinect2(p)]
    if name.endswith(".csv") and len(first.split()) == importers.MSRC12_COLUMNS:
        return lambda p: [importers.load_msrc12(p)]
    if name.endswith(".txt") and len(first.split()) == importers.UTKINECT_COLUMNS:
        return lambda p: [importers.load_utkinect(p)]
    if name.endswith(".txt") and importers.msr_action3d.is_msr_action3d(first):
        return lambda p: [importers.load_msr_action3d(p)]
    return None


def _first_line(path: Path) -> str:
    with open(path, encoding="utf-8", errors="replace") as stream:
        return stream.readline().strip()
