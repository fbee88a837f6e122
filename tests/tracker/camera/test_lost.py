"""Lost tracking is said, never papered over: blank video, nobody in view, a person leaving."""

from __future__ import annotations

import numpy as np
import pytest

from recogniser.joints import JOINTS
from tracker.camera.flat_pose import FlatPoseEstimator
from tracker.camera.pipeline import FrontEndBackend, track_frames
from tracker.camera.sources import Frame, ImageFolderSource, VideoSource

cv2 = pytest.importorskip("cv2")


def flat_backend() -> FrontEndBackend:
    return FrontEndBackend("flat", FlatPoseEstimator)


def assert_lost(pose) -> None:
    assert not pose.tracked
    assert np.isnan(pose.joints).all() and np.isnan(pose.pixels).all()
    assert pose.joints.shape == (len(JOINTS), 3)


def test_a_black_video_is_lost_in_every_frame(tmp_path) -> None:
    path = tmp_path / "black.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter.fourcc(*"MJPG"), 30.0, (640, 480))
    for _ in range(15):
        writer.write(np.zeros((480, 640, 3), np.uint8))
    writer.release()
    poses = [t.pose for t in track_frames(VideoSource(path).frames(), flat_backend())]
    assert len(poses) == 15
    for pose in poses:
        assert_lost(pose)


def test_a_person_who_leaves_is_lost_and_found_again_when_back(asl_clip) -> None:
    """Frames of a real person, then an empty room (the clip's own background), then the
    person again: lost while away, tracked again within a few frames of coming back."""
    _, frames = asl_clip("again")
    person = list(frames[:30])
    empty_room = frames[0].copy()
    empty_room[:, 120:520] = frames[0][:, :10].mean(axis=(0, 1))  # the person painted out
    sequence = person + [empty_room] * 30 + person
    frames_in = [Frame(i / 30, image, i) for i, image in enumerate(sequence)]
    poses = [t.pose for t in track_frames(frames_in, flat_backend())]
    tracked = np.array([p.tracked for p in poses])
    assert tracked[5:30].all()
    # the face coasts for at most 0.5 s (15 frames), then the person is lost
    assert not tracked[30 + 16 : 60].any()
    for pose in poses[30 + 16 : 60]:
        assert_lost(pose)
    assert tracked[60 + 3 :].all()  # confirmed again within three frames


def test_gaps_in_the_frames_reset_the_person(asl_clip) -> None:
    """A gap frame (no picture: the camera stopped) is lost and nothing is carried over."""
    _, frames = asl_clip("yes")
    frames_in = [Frame(i / 30, frames[i], i) for i in range(10)]
    frames_in.append(Frame(10 / 30, None, -1, reason="camera not delivering"))
    frames_in += [Frame(i / 30, frames[i], i) for i in range(11, 14)]
    poses = [t.pose for t in track_frames(frames_in, flat_backend())]
    assert poses[9].tracked
    assert_lost(poses[10])
    assert poses[10].state == "camera not delivering"
    # After the gap the face must be found afresh (tentative, then confirmed).
    assert not poses[11].tracked and poses[12].tracked


def test_an_image_folder_with_a_broken_file_skips_it_and_keeps_the_rest(tmp_path, asl_clip):
    _, frames = asl_clip("yes")
    for i in range(4):
        cv2.imwrite(str(tmp_path / f"frame{i + 1}.png"), frames[i])
    (tmp_path / "frame10.png").write_bytes(b"not a png")
    source = ImageFolderSource(tmp_path, fps=10)
    got = list(source.frames())
    assert [f.index for f in got] == [0, 1, 2, 3]
    assert [f.stamp for f in got] == pytest.approx([0.0, 0.1, 0.2, 0.3])
    assert [p.name for p in source.skipped] == ["frame10.png"]


def test_unusable_sources_raise_clear_errors(tmp_path) -> None:
    with pytest.raises(FileNotFoundError, match="no video file"):
        VideoSource(tmp_path / "missing.mp4")
    (tmp_path / "notes.txt").write_text("hello")
    with pytest.raises(ValueError, match="cannot read"):
        VideoSource(tmp_path / "notes.txt")
    with pytest.raises(ValueError, match="holds no images"):
        ImageFolderSource(tmp_path)
