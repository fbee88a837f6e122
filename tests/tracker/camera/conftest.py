"""Fixtures for the camera tracker's tests: real clips from the shared data, read once.

The ``intel_asl_gestures`` clips are split by the person and clothes in them
(:data:`tracker.camera.evaluation.ASL_HELD_OUT`): accuracy assertions run on held-out
clips only.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

cv2 = pytest.importorskip("cv2", reason="the camera tracker needs the tracker extra (OpenCV)")


@lru_cache(maxsize=8)
def _read(path: str) -> tuple[np.ndarray, ...]:
    capture = cv2.VideoCapture(path)
    frames = []
    ok, frame = capture.read()
    while ok:
        frames.append(frame)
        ok, frame = capture.read()
    capture.release()
    return tuple(frames)


@pytest.fixture(scope="session")
def video_dir(shared_data: Path) -> Path:
    folder = shared_data / "video"
    if not folder.is_dir():
        pytest.skip(f"no video folder in {shared_data}")
    return folder


@pytest.fixture(scope="session")
def asl_clip(video_dir: Path):
    """``asl_clip(name) -> (path, frames)`` for an intel_asl_gestures clip."""

    def load(name: str) -> tuple[Path, tuple[np.ndarray, ...]]:
        path = video_dir / "intel_asl_gestures" / f"{name}.mkv"
        if not path.is_file():
            pytest.skip(f"missing clip {path}")
        return path, _read(str(path))

    return load


@pytest.fixture(scope="session")
def jhmdb(video_dir: Path):
    """The JHMDB goalkeeper clip: (path, frames, annotated joints ``(40, 15, 2)``)."""
    folder = video_dir / "jhmdb_goalkeeper_catch"
    path = folder / "Goal_Keeping_Tips_catch_f_cm_np1_fr_med_2.avi"
    if not path.is_file():
        pytest.skip(f"missing clip {path}")
    from tracker.camera.evaluation import read_jhmdb

    return path, _read(str(path)), read_jhmdb(folder / "joint_positions.mat")
