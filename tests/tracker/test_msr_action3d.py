"""The MSR Action3D importer on the real files, and the LabanotationSuite Kinect v2 takes
through ``load_any``; synthetic bad files for the errors."""

from __future__ import annotations

import numpy as np
import pytest

from recogniser.joints import JOINTS, kinect_to_canonical
from recogniser.track import RecordingError
from tracker.importers import ACTIONS, CIRCLE_ACTION, MSR_JOINTS, load_msr_action3d
from tracker.importers.msr_action3d import NECK_FRACTION, TORSO_FRACTION
from tracker.load import load_any

CIRCLE = "MSRAction3D/a09_s01_e01_skeleton3D.txt"  # 38 frames, the right hand draws a circle
GAP = "MSRAction3D/a13_s02_e02_skeleton3D.txt"  # 30 frames, 13-24 without a skeleton
LABANOTATION = "LabanotationSuite_Kinect2_demos"


def raw_frames(path) -> np.ndarray:
    return np.loadtxt(path).reshape(-1, len(MSR_JOINTS), 4)


def test_take_is_labelled_timed_at_15_fps_and_maps_the_measured_joints(shared_data):
    path = shared_data / CIRCLE
    raw = raw_frames(path)

    track = load_msr_action3d(path)

    assert (track.label, track.subject) == (CIRCLE_ACTION, "s01")
    assert track.label == "a09 draw circle" and len(ACTIONS) == 20
    assert track.joint_names == JOINTS
    assert track.n_frames == 38
    assert track.frame_rate == pytest.approx(15.0)
    # File joint 13 (1-based) is HandRight, joint 20 the head: not the Kinect SDK order.
    assert np.array_equal(track.joint("hand_right"), kinect_to_canonical(raw[:, 12, :3]))
    assert np.array_equal(track.joint("head"), kinect_to_canonical(raw[:, 19, :3]))
    assert np.array_equal(track.joint("elbow_left"), kinect_to_canonical(raw[:, 7, :3]))
    assert not np.isnan(track.positions).any()


def test_the_circle_is_drawn_by_the_right_hand(shared_data):
    track = load_msr_action3d(shared_data / CIRCLE)
    torso = track.joint("torso")

    right = np.ptp(track.joint("hand_right") - torso, axis=0)
    left = np.ptp(track.joint("hand_left") - torso, axis=0)

    assert right.max() > 0.4 and left.max() < 0.2


def test_torso_and_neck_are_rebuilt_where_the_kinect_sdk_puts_them(shared_data):
    path = shared_data / CIRCLE
    raw = kinect_to_canonical(raw_frames(path)[..., :3])
    shoulders = raw[:, [0, 1]].mean(axis=1)
    hips = raw[:, [4, 5]].mean(axis=1)

    track = load_msr_action3d(path)
    torso, neck = track.joint("torso"), track.joint("neck")

    # On the shoulder-hip line, 0.63 of the way down (the file's own Spine is ~10 cm behind).
    assert np.allclose(torso, shoulders + TORSO_FRACTION * (hips - shoulders))
    assert np.allclose(neck, shoulders + NECK_FRACTION * (shoulders - hips))
    file_spine = raw[:, 3]
    assert np.median(np.abs(file_spine[:, 2] - torso[:, 2])) > 0.05  # why it is rebuilt
    assert (track.joint("head")[:, 1] > neck[:, 1]).all()
    assert (neck[:, 1] > torso[:, 1]).all()


def test_subjects_left_is_on_the_cameras_right(shared_data):
    track = load_msr_action3d(shared_data / CIRCLE)
    width = track.joint("shoulder_left")[:, 0] - track.joint("shoulder_right")[:, 0]
    assert (width > 0.2).all() and (width < 0.5).all()
    assert (track.joint("torso")[:, 2] < -1.0).all()  # in front of the camera


def test_frames_without_a_skeleton_are_dropped_leaving_a_gap(shared_data):
    track = load_msr_action3d(shared_data / GAP)

    assert track.n_frames == 30 - 12
    steps = np.diff(track.times)
    assert steps.max() == pytest.approx(13 / 15)  # frame 12 then frame 25
    assert np.sum(steps > 0.1) == 1


def test_load_any_reads_msr_files_and_the_folder(shared_data):
    [track] = load_any(shared_data / CIRCLE)
    assert track.label == CIRCLE_ACTION

    tracks = load_any(shared_data / "MSRAction3D")  # SOURCE.txt is passed over
    assert len(tracks) == 270
    assert {t.subject for t in tracks} == {"s01", "s02", "s03", "s04", "s05"}
    assert sum(t.label == CIRCLE_ACTION for t in tracks) == 15


def test_load_any_reads_every_labanotation_take_and_the_come_here(shared_data):
    folder = shared_data / LABANOTATION
    assert len(load_any(folder)) == 6

    [comehere] = load_any(folder / "Ges04_comehere.csv")
    assert 29 < comehere.frame_rate < 31
    assert comehere.tracked().all()
    # A beckoning "come here" with the left hand: raised above the torso, pulled in and out.
    left = comehere.joint("hand_left") - comehere.joint("torso")
    raised = left[:, 1] > 0.2
    assert 2.5 < raised.sum() / comehere.frame_rate < 4.0
    depth = left[raised, 2]
    crossings = np.sum(np.diff(np.sign(depth - np.median(depth))) != 0)
    assert crossings >= 5  # several pulls, not one reach


def write_msr(path, frames: np.ndarray) -> None:
    rows = frames.reshape(-1, 4)
    path.write_text("".join(" ".join(f"{v:.6f}" for v in row) + "\n" for row in rows))


def a_frame(value: float = 1.0) -> np.ndarray:
    frame = np.full((len(MSR_JOINTS), 4), value)
    frame[:, 2] = 2.5
    return frame


def test_a_partial_last_frame_is_an_error_naming_the_file(tmp_path):
    path = tmp_path / "a01_s01_e01_skeleton3D.txt"
    write_msr(path, np.stack([a_frame(), a_frame()]))
    with path.open("a") as stream:
        stream.write("0.1 0.2 2.5 1.0\n")

    with pytest.raises(RecordingError, match=r"a01_s01_e01_skeleton3D\.txt: 41 rows"):
        load_msr_action3d(path)


def test_a_take_without_any_skeleton_is_an_error(tmp_path):
    path = tmp_path / "a01_s01_e01_skeleton3D.txt"
    write_msr(path, np.zeros((3, len(MSR_JOINTS), 4)))

    with pytest.raises(RecordingError, match="no frame has a skeleton"):
        load_msr_action3d(path)


def test_a_bad_number_names_the_frame_and_line(tmp_path):
    path = tmp_path / "a01_s01_e01_skeleton3D.txt"
    write_msr(path, np.stack([a_frame(), a_frame()]))
    lines = path.read_text().splitlines()
    lines[25] = "0.1 oops 2.5 1.0"
    path.write_text("\n".join(lines) + "\n")

    with pytest.raises(RecordingError, match="line 26") as error:
        load_msr_action3d(path)
    assert error.value.frame == 25  # the data row (frames here are 20 rows each)


def test_a_notes_file_with_four_words_is_not_taken_for_a_take(tmp_path):
    (tmp_path / "notes.txt").write_text("four words per line\n")
    write_msr(tmp_path / "a02_s03_e01_skeleton3D.txt", np.stack([a_frame(), a_frame()]))

    [track] = load_any(tmp_path)

    assert (track.label, track.subject) == ("a02 horizontal arm wave", "s03")
