"""``pantomime track`` end to end: a real clip in, joint frames read by the service over real
Zenoh on loopback, a recording on disk, an annotated video."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from cli.main import main as pantomime
from contract import keys
from contract.payload import decode_frame
from contract.recording import load_recordings
from recogniser.joints import JOINTS
from service.testing import loopback_endpoint, poll_until
from tracker.camera.camera_pose import CameraPose
from tracker.track_cmd import TrackSettings, track

cv2 = pytest.importorskip("cv2")
zenoh = pytest.importorskip("zenoh")


@pytest.fixture(scope="module")
def model():
    from contract.fitted import shipped_rejection
    from recogniser.model import BehaviourModel
    from recogniser.pipeline import fit_library
    from recogniser.synthetic_flights import synthetic_behaviours

    pipeline, config = fit_library(synthetic_behaviours(30, random_state=0))
    return BehaviourModel.from_pipeline(pipeline).with_rejection(shipped_rejection()), config


def test_tracked_frames_reach_the_service_with_user_ned_and_are_saved_and_viewed(
    asl_clip, model, tmp_path
) -> None:
    from contract.session import make_config
    from service.hub import StreamHub
    from service.zenoh_bridge import ZenohBridge

    path, frames = asl_clip("yes")
    endpoint = loopback_endpoint()
    camera = CameraPose(north=0.0, east=0.0, down=-1.2, yaw=0.0, pitch=0.0)
    settings = TrackSettings(
        video=str(path),
        backend="flat",
        user="dana",
        connect=(endpoint,),
        speed=0.0,
        camera_pose=camera,
        save=str(tmp_path / "session"),
        view=str(tmp_path / "view.avi"),
        wait=10.0,
    )
    hub = StreamHub(*model)
    payloads: list[bytes] = []
    with ZenohBridge(hub, make_config(listen=[endpoint])) as bridge:
        assert bridge.session is not None
        with bridge.session.declare_subscriber(
            keys.joints("dana"), lambda s: payloads.append(s.payload.to_bytes())
        ):
            summary = track(settings)
            assert poll_until(lambda: len(payloads) >= summary.published)
    assert summary.frames == summary.published == len(frames) == hub.metrics.frames_in
    assert hub.metrics.frames_dropped == 0 and hub.rejected_frames() == 0
    decoded = [decode_frame(p) for p in payloads]  # the service's own decoder
    assert [f.seq for f in decoded] == list(range(len(frames)))
    assert all(b.time > a.time for a, b in itertools.pairwise(decoded))
    tracked = [bool(np.isfinite(f.positions[JOINTS.index("head")]).all()) for f in decoded]
    assert sum(tracked) == summary.tracked >= 0.9 * len(frames)
    for frame, is_tracked in zip(decoded, tracked, strict=True):
        if is_tracked:
            north, east, down = frame.user_ned
            assert 0.5 < north < 4.0 and abs(east) < 1.0 and down == 0.0  # ahead, on the ground
        else:
            assert frame.user_ned is None and np.isnan(frame.positions).all()  # lost: nothing
    # --save: the same joints as a recording folder
    (recording,) = load_recordings(tmp_path / "session")
    assert recording.n_frames == len(frames) and recording.joint_names == JOINTS
    assert recording.positions == pytest.approx(
        np.array([f.positions for f in decoded]), nan_ok=True
    )
    assert recording.times == pytest.approx(np.arange(len(frames)) / 30.0)
    # --view: one annotated frame per source frame
    video = cv2.VideoCapture(str(tmp_path / "view.avi"))
    count = 0
    while video.read()[0]:
        count += 1
    assert count == summary.view_frames == len(frames)


def test_annotated_frames_go_to_the_console_as_jpegs_at_most_at_the_rate_asked(
    asl_clip, tmp_path
) -> None:
    from contract.session import make_config

    path, frames = asl_clip("yes")
    endpoint = loopback_endpoint()
    views: list[bytes] = []
    with zenoh.open(make_config(listen=[endpoint])) as console:
        with console.declare_subscriber(keys.ALL_VIEWS, lambda s: views.append(bytes(s.payload))):
            # 10 a second from a 30 fps clip replayed in real time: about every third frame.
            settings = TrackSettings(
                video=str(path), backend="flat", user="dana", connect=(endpoint,),
                speed=1.0, max_frames=45, publish_view=10.0, wait=10.0,
            )  # fmt: skip
            summary = track(settings)
            assert poll_until(lambda: len(views) >= summary.views_published)
    assert len(views) == summary.views_published
    assert 2 <= summary.views_published <= 45 / 3 + 1  # 1.5 s of clip at <= 10 a second
    height, width = frames[0].shape[:2]
    for jpeg in views:
        assert jpeg.startswith(keys.JPEG_MAGIC) and len(jpeg) <= keys.MAX_VIEW_BYTES
        image = cv2.imdecode(np.frombuffer(jpeg, np.uint8), cv2.IMREAD_COLOR)
        assert image.shape[1] == min(width, 640)
        assert image.shape[0] == round(height * image.shape[1] / width)


def test_a_replay_is_paced_by_the_source_clock(asl_clip) -> None:
    """At speed 1 a 30 fps clip of n frames takes (n - 1) / 30 s of wall time at least."""
    path, _frames = asl_clip("yes")
    settings = TrackSettings(video=str(path), backend="flat", speed=1.0, max_frames=30, wait=0)
    summary = track(settings)
    assert summary.frames == 30
    assert summary.seconds >= 29 / 30
    assert summary.fps <= 31.0


def test_the_command_line_reports_bad_input_in_one_line(tmp_path, capsys) -> None:
    assert pantomime(["track", "--video", str(tmp_path / "none.mp4"), "--wait", "0"]) == 2
    assert "no video file" in capsys.readouterr().err
    assert pantomime(["track", "--wait", "0"]) == 2
    assert "exactly one source" in capsys.readouterr().err
    clip = tmp_path / "x.mp4"
    clip.write_bytes(b"")
    assert pantomime(["track", "--video", str(clip), "--camera-pose", "1,2"]) == 2
    assert "NORTH,EAST,DOWN,YAW,PITCH" in capsys.readouterr().err
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "keep.txt").write_text("mine")
    args = ["track", "--video", str(clip), "--save", str(tmp_path / "full"), "--wait", "0"]
    assert pantomime(args) == 2
    assert "not an empty folder" in capsys.readouterr().err
    assert (tmp_path / "full" / "keep.txt").read_text() == "mine"


def test_the_thesis_backend_tracks_a_real_clip_into_the_service(
    asl_clip, model, tmp_path, shared_data
) -> None:
    """The default backend end to end: front end + thesis pose model (a small one, trained
    in seconds) -> frames the service's hub decodes and streams."""
    import warnings

    from contract.session import make_config
    from service.hub import StreamHub
    from service.zenoh_bridge import ZenohBridge
    from tracker.thesis import TrainingConfig, save_model, train_model

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pose_model = train_model(
            shared_data / "MSRC12",
            TrainingConfig.small(),
            subjects=("p01", "p02"),
            limit_per_subject=2,
        )
    model_file = save_model(pose_model, tmp_path / "pose.npz")
    path, frames = asl_clip("yes")
    endpoint = loopback_endpoint()
    hub = StreamHub(*model)
    settings = TrackSettings(
        video=str(path),
        backend="thesis",
        user="erin",
        connect=(endpoint,),
        speed=0.0,
        thesis_model=str(model_file),
    )
    with ZenohBridge(hub, make_config(listen=[endpoint])):
        summary = track(settings)
        assert poll_until(lambda: hub.metrics.frames_in >= summary.published)
    assert summary.note == "" and summary.published == len(frames)
    assert hub.metrics.frames_dropped == 0 and hub.rejected_frames() == 0
    assert summary.tracked >= 0.9 * len(frames)
    assert hub.history("erin")  # the stream made decisions from the thesis tracker's joints
