"""The fixed MSRC-12 subject split of the pose model: who trains it, who tests it.

Training: subjects ``p01``-``p15``. Held out for testing: ``p16``-``p30``. This is the
split the rest of pantomime already uses for MSRC-12 (the recogniser's gates were tuned on
p01-p15, ``docs/evaluation.md``), so that an evaluation chaining the tracker and the
recogniser holds the same people out of both. Each half has all 12 gestures (178 of the
356 sequences are training). The numbering carries no order that could bias it: people
were numbered as recorded and every half mixes the instruction modalities.

The choices made by looking at results (the estimator's readout, the cap on EM's states)
were made by fitting on p01-p10 and checking on p11-p15 (:data:`TUNING_FIT`,
:data:`TUNING_CHECK`; ``python -m bench.tracker_pose_bench --tuning``); the others (camera
and body ranges, coverage radius, subspace size, component range) were set beforehand and
are argued where they are defined. The test people informed none of them.

This module reads the dataset's files (through :func:`tracker.importers.load_msrc12`); the
rest of :mod:`tracker.thesis` is numeric.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from recogniser.track import JointTrack, RecordingError

TRAIN_SUBJECTS: tuple[str, ...] = tuple(f"p{n:02d}" for n in range(1, 16))
TEST_SUBJECTS: tuple[str, ...] = tuple(f"p{n:02d}" for n in range(16, 31))
TUNING_FIT: tuple[str, ...] = tuple(f"p{n:02d}" for n in range(1, 11))
TUNING_CHECK: tuple[str, ...] = tuple(f"p{n:02d}" for n in range(11, 16))


def msrc12_files(root: str | Path, subjects: Iterable[str]) -> list[Path]:
    """The MSRC-12 sequence files of ``subjects`` under ``root`` (the ``MSRC12`` folder or
    its ``data`` folder), in name order."""
    root = Path(root)
    folder = root / "data" if (root / "data").is_dir() else root
    wanted = set(subjects)
    files = sorted(
        path
        for path in folder.glob("*.csv*")
        if path.name.endswith((".csv", ".csv.xz"))
        and path.name.split("_")[-1].split(".")[0] in wanted
    )
    if not files:
        raise RecordingError(f"holds no MSRC-12 sequence of subjects {sorted(wanted)}", str(folder))
    return files


def load_msrc12_subjects(
    root: str | Path, subjects: Iterable[str], *, limit_per_subject: int | None = None
) -> list[JointTrack]:
    """Load the sequences of ``subjects`` (at most ``limit_per_subject`` each, in name order)."""
    from tracker.importers import load_msrc12

    files = msrc12_files(root, subjects)
    if limit_per_subject is not None:
        per: dict[str, int] = {}
        chosen = []
        for path in files:
            subject = path.name.split("_")[-1].split(".")[0]
            if per.get(subject, 0) < limit_per_subject:
                per[subject] = per.get(subject, 0) + 1
                chosen.append(path)
        files = chosen
    return [load_msrc12(path) for path in files]
