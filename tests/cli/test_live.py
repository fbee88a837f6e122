"""``pantomime live``: sim, service and camera tracker in one command, on a real clip."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest


def test_live_tracks_a_real_clip_into_the_service_and_flies_nothing_unasked(shared_data):
    clip = shared_data / "video" / "intel_asl_gestures" / "again.mkv"
    done = subprocess.run(
        [sys.executable, "-m", "cli", "live", "--video", str(clip), "--backend", "flat",
         "--speed", "0", "--port", "0", "--exit-at-end"],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-2000:]
    out = done.stdout
    assert "control token for this run:" in out and "gesture control off" in out
    assert re.search(r"operator's console: open http://127\.0\.0\.1:\d+/console/", out), out
    assert re.search(r"pilot: tracked", out), out  # the person in the clip is found
    tracked = int(re.search(r"tracker: (\d+) frames", out)[1])  # type: ignore[index]
    received = int(re.search(r"service: (\d+) frames in \(0 dropped\)", out)[1])  # type: ignore[index]
    assert received == tracked == 77  # the clip's every frame reached the service
    assert re.search(r"(\d+) intents", out)[1] == "0"  # type: ignore[index]
    assert "drone:" not in out  # gestures are off: nothing was commanded


def test_live_refuses_to_fly_an_external_vehicle_by_gestures_unless_told():
    done = subprocess.run(
        [sys.executable, "-m", "cli", "live", "--vehicle", "udpin://0.0.0.0:14540", "--fly"],
        capture_output=True, text=True, timeout=60,
    )  # fmt: skip
    assert done.returncode == 2 and "--fly-external" in done.stderr
    assert "Traceback" not in done.stderr


@pytest.mark.parametrize("flag", ["--no-train"])
def test_live_without_a_pose_model_says_how_to_make_one(tmp_path, flag):
    env = {"PANTOMIME_CACHE": str(tmp_path), "PATH": "/usr/bin:/bin"}
    done = subprocess.run(
        [sys.executable, "-m", "cli", "live", "--video", "x.mkv", "--backend", "thesis", flag],
        capture_output=True, text=True, timeout=60, env=env,
    )  # fmt: skip
    assert done.returncode == 2 and "pantomime track train" in done.stdout


@pytest.mark.xfail(
    strict=False,
    reason="known bug: in a full make test run pantomime live did not exit within 60 s of "
    "Ctrl-C (twice); alone it passes (4 passed in 11 s). Not found yet.",
)
def test_live_keeps_the_service_and_console_up_after_the_video_until_ctrl_c(shared_data):
    import signal
    import urllib.request

    clip = shared_data / "video" / "intel_asl_gestures" / "again.mkv"
    process = subprocess.Popen(
        [sys.executable, "-u", "-m", "cli", "live", "--video", str(clip), "--backend", "flat",
         "--speed", "0", "--port", "0"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        lines = []
        assert process.stdout is not None
        for line in process.stdout:
            lines.append(line)
            if "stay up: Ctrl-C to stop" in line:
                break
        out = "".join(lines)
        assert "stay up" in out, out + process.stderr.read()  # type: ignore[union-attr]
        url = re.search(r"operator's console: open (http://\S+/console/)", out)[1]  # type: ignore[index]
        assert process.poll() is None  # still running after the video ended
        with urllib.request.urlopen(url, timeout=10) as answer:
            assert answer.status == 200  # the console still answers
        process.send_signal(signal.SIGINT)
        # Ctrl-C ends the service, simulator and tracker in turn: over 30 s once on this
        # 2-core machine while a second test suite ran.
        assert process.wait(timeout=60) == 0
        assert "Traceback" not in process.stderr.read()  # type: ignore[union-attr]
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
