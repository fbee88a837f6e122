"""The newcomer's path: what is missing is said first, offline sources start at once, the
camera model has square pixels, the overlay is readable at any frame size."""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np
import pytest

from tracker.camera.backends import AUTO, BackendUnavailable, make_backend, resolve
from tracker.camera.pipeline import DEFAULT_FOV, intrinsics_for
from tracker.track_cmd import TrackSettings, subscriber_wait, track

cv2 = pytest.importorskip("cv2")
pytest.importorskip("zenoh")


def _pantomime(*args: str, env: dict | None = None, timeout: float = 60):
    import os

    return subprocess.run(
        [sys.executable, "-m", "cli", *args],
        capture_output=True, text=True, timeout=timeout, env={**os.environ, **(env or {})},
    )  # fmt: skip


def test_a_missing_blazepose_is_said_first_with_the_command_that_fixes_it(tmp_path) -> None:
    # The video does not exist either: the backend is said first, before the source.
    env = {"PANTOMIME_BLAZEPOSE_PYTHON": str(tmp_path / "no-python")}
    done = _pantomime("track", "--video", str(tmp_path / "none.mp4"), "--backend", "blazepose",
                      env=env)  # fmt: skip
    assert done.returncode == 2
    assert "make blazepose" in done.stderr and "no video" not in done.stderr
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr


def test_with_neither_backend_ready_auto_says_make_blazepose(tmp_path, monkeypatch) -> None:
    monkeypatch.setenv("PANTOMIME_BLAZEPOSE_PYTHON", str(tmp_path / "no-python"))
    monkeypatch.setenv("PANTOMIME_CACHE", str(tmp_path))  # no thesis model there
    assert resolve(AUTO) == "thesis"
    with pytest.raises(BackendUnavailable, match=r"run `make blazepose`"):
        make_backend(AUTO)
    with pytest.raises(BackendUnavailable, match=r"pantomime track train"):
        make_backend("thesis")


def test_a_missing_thesis_model_is_said_at_once_not_after_a_subscriber_wait(
    tmp_path, asl_clip
) -> None:
    path, _ = asl_clip("yes")
    started = time.monotonic()
    env = {"PANTOMIME_CACHE": str(tmp_path)}
    done = _pantomime("track", "--video", str(path), "--backend", "thesis",
                      "--connect", "tcp/127.0.0.1:9", env=env)  # fmt: skip
    took = time.monotonic() - started
    assert done.returncode == 2 and "pantomime track train" in done.stderr
    assert took < 8.0  # no 10 s wait for the unreachable router before saying so


def test_offline_sources_start_at_once_and_live_ones_wait_for_a_subscriber() -> None:
    assert subscriber_wait(TrackSettings(video="x.mp4"), live=False) == 0.0
    assert subscriber_wait(TrackSettings(images="frames/"), live=False) == 0.0
    assert subscriber_wait(TrackSettings(camera=0), live=True) == 10.0
    # a replay into a named service waits until it has subscribed (milliseconds when it is up)
    assert subscriber_wait(TrackSettings(video="x.mp4", connect=("tcp/h:7447",)), False) == 10
    assert subscriber_wait(TrackSettings(video="x.mp4", wait=2.5), live=False) == 2.5


def test_a_replay_with_nobody_listening_starts_at_once_and_says_no_wait(asl_clip) -> None:
    path, _ = asl_clip("yes")
    said: list[str] = []
    first: list[float] = []
    started = time.monotonic()
    summary = track(
        TrackSettings(video=str(path), backend="flat", speed=0.0, max_frames=5),
        on_frame=lambda _: first.append(time.monotonic()),
        say=said.append,
    )
    assert summary.frames == 5 and summary.backend == "flat"
    assert not any("waiting" in line for line in said)
    assert first[0] - started < 5.0  # not the 10 s subscriber wait of before


def test_a_live_source_says_that_it_waits_for_a_subscriber() -> None:
    from tracker.camera.sources import Frame

    class Camera:
        live, fps, dropped = True, 30.0, 0

        def frames(self):
            yield Frame(0.0, np.zeros((48, 64, 3), np.uint8), 0)

        def close(self):
            pass

    said: list[str] = []
    track(TrackSettings(camera=0, backend="flat", wait=0.6), source=Camera(), say=said.append)
    assert any("waiting up to 0.6 s for a subscriber" in line for line in said)


@pytest.mark.parametrize(("width", "height"), [(640, 480), (1280, 720), (720, 1280), (320, 240)])
def test_the_default_camera_has_square_pixels_from_a_field_of_view(width, height) -> None:
    k = intrinsics_for(width, height)
    assert k.fx == k.fy
    across = np.degrees(2 * np.arctan(max(width, height) / 2 / k.fx))
    assert across == pytest.approx(DEFAULT_FOV)
    assert (k.cx, k.cy) == ((width - 1) / 2, (height - 1) / 2)
    assert intrinsics_for(640, 480).fx == pytest.approx(525.0)  # the thesis's camera
    wide = intrinsics_for(width, height, fov=90.0)
    assert wide.fx == pytest.approx(max(width, height) / 2)
    with pytest.raises(ValueError, match="field of view"):
        intrinsics_for(width, height, fov=0.0)


def test_overlay_lines_and_text_grow_with_the_frame() -> None:
    from tracker.body import BodyPose
    from tracker.camera.overlay import draw_overlay

    def text_rows(height: int, width: int) -> int:
        canvas = draw_overlay(np.zeros((height, width, 3), np.uint8), BodyPose.lost(1.0))
        white = (canvas == 255).all(axis=2)
        rows = np.nonzero(white.any(axis=1))[0]
        return int(rows.max() - rows.min() + 1)

    small, large = text_rows(480, 640), text_rows(1080, 1920)
    assert large >= 2.0 * small  # the state line is as readable on a full-HD frame
