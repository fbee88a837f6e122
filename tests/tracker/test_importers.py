"""The dataset importers: real data (small slices) and synthetic bad files.

Real files read here are the shared datasets in place (never copied). MSRC-12 files are
large, so only two are read.
"""

from __future__ import annotations

import lzma
from pathlib import Path

import numpy as np
import pytest

from recogniser.joints import JOINTS, kinect_to_canonical
from recogniser.track import JointTrack, RecordingError
from tracker.importers import (
    GESTURES,
    KINECT_V1_JOINTS,
    KINECT_V2_JOINTS,
    load_kinect2,
    load_msrc12,
    load_msrc12_action_points,
    load_natops,
    load_natops_array,
    load_utkinect,
    load_utkinect_labels,
    msrc12_instances,
    utkinect_segments,
)
from tracker.importers._table import read_table
from tracker.load import load_any

MSRC12_GOGGLES = "MSRC12/data/P1_1_4_p06.csv.xz"  # 1684 rows, 375 without a skeleton
MSRC12_LOST = "MSRC12/data/P1_1_10_p06.csv.xz"  # tracking lost for ~67 s mid-take
UTKINECT = "UTKinect_Action3D/joints/joints_s01_e01.txt"
KINECT2 = "LabanotationSuite_Kinect2_demos/Ges01_wavehand.csv"
NATOPS = "NATOPS_UEA/NATOPS_TRAIN.ts"


# --- body geometry on real data ----------------------------------------------------------


def median_joint(track: JointTrack, name: str) -> np.ndarray:
    return np.nanmedian(track.joint(name), axis=0)


@pytest.mark.parametrize(
    ("relative", "loader"),
    [(MSRC12_GOGGLES, load_msrc12), (UTKINECT, load_utkinect), (KINECT2, load_kinect2)],
)
def test_real_skeletons_stand_upright_facing_the_camera(shared_data, relative, loader):
    track = loader(shared_data / relative)
    head, torso, neck = (median_joint(track, j) for j in ("head", "torso", "neck"))
    left, right = median_joint(track, "shoulder_left"), median_joint(track, "shoulder_right")

    assert track.joint_names == JOINTS
    assert head[1] > neck[1] > torso[1]  # y is up
    assert torso[2] < -1.0  # in front of the camera, which looks along -z
    # Facing the camera, the subject's own left shoulder is on the camera's right (+x).
    assert 0.2 < left[0] - right[0] < 0.5
    assert not (track.positions == 0).all(axis=2).any()  # never zero for "untracked"


def kinect_handedness(xyz: np.ndarray, order: tuple[str, ...]) -> np.ndarray:
    """Per frame, (shoulder left - shoulder right) . (up x forward) in the canonical frame.

    ``up x forward`` is the subject's anatomical left in any right-handed frame, with up
    from hip to head and forward from ankle to foot. So this is positive if and only if the
    data's "left" is the subject's own left, whichever way they face: a mirrored recording
    or swapped names would make it negative.
    """
    canonical = kinect_to_canonical(xyz)

    def joint(name):
        return canonical[:, order.index(name)]

    hip = "HipCenter" if "HipCenter" in order else "SpineBase"
    up = joint("Head") - joint(hip)
    forward = (joint("FootLeft") - joint("AnkleLeft")) + (joint("FootRight") - joint("AnkleRight"))
    left = np.cross(up, forward)
    return np.einsum("ij,ij->i", joint("ShoulderLeft") - joint("ShoulderRight"), left)


@pytest.mark.parametrize(
    ("relative", "order", "width", "sep"),
    [
        (MSRC12_GOGGLES, KINECT_V1_JOINTS, 4, None),
        (UTKINECT, KINECT_V1_JOINTS, 3, None),
        (KINECT2, KINECT_V2_JOINTS, 4, ","),
    ],
)
def test_kinect_left_is_the_subjects_own_left(shared_data, relative, order, width, sep):
    table = read_table(shared_data / relative, 1 + width * len(order), sep=sep)
    joints = table[:, 1:].reshape(len(table), len(order), width)
    joints = joints[(joints != 0).any(axis=(1, 2))]  # frames with a skeleton
    xyz = joints[..., :3]

    assert (kinect_handedness(xyz, order) > 0).mean() > 0.9
    # The check has teeth: the same data seen in a mirror fails it.
    assert (kinect_handedness(xyz * [-1, 1, 1], order) < 0).mean() > 0.9


# --- MSRC-12 -----------------------------------------------------------------------------


def test_msrc12_sequence(shared_data):
    track = load_msrc12(shared_data / MSRC12_GOGGLES)

    assert (track.label, track.subject) == ("G4 Goggles", "p06")
    assert track.n_frames == 1684 - 375  # the frames without a skeleton are dropped
    assert track.times[0] == pytest.approx(1402.597474)  # microseconds -> seconds
    assert 29 < track.frame_rate < 31
    assert track.tracked().all()


def test_msrc12_keeps_the_gap_where_tracking_was_lost(shared_data):
    track = load_msrc12(shared_data / MSRC12_LOST)

    assert track.n_frames == 3538 - 2035
    assert np.diff(track.times).max() > 60.0


def test_msrc12_action_points_fall_inside_the_sequence(shared_data):
    track = load_msrc12(shared_data / MSRC12_GOGGLES)
    points = load_msrc12_action_points(shared_data / MSRC12_GOGGLES)

    assert len(points) == 10
    assert {p.label for p in points} == {"G4 Goggles"}
    # First tag 70268686809 ticks, converted as in the official load_tagstream.m.
    assert points[0].time == pytest.approx((70268686809 * 1000 + 49875 / 2) / 49875 * 1e-6)
    assert all(track.times[0] < p.time < track.times[-1] for p in points)


def test_msrc12_instances_are_windows_around_the_action_points(shared_data):
    path = shared_data / MSRC12_GOGGLES
    points = load_msrc12_action_points(path)

    instances = msrc12_instances(path, before=1.0, after=0.5)

    assert len(instances) == len(points)
    for point, instance in zip(points, instances, strict=True):
        assert instance.label == "G4 Goggles"
        assert instance.subject == "p06"
        assert point.time - 1.0 <= instance.times[0] < point.time < instance.times[-1]
        assert instance.times[-1] <= point.time + 0.5
        assert 40 <= instance.n_frames <= 46  # 1.5 s at 30 Hz


def test_msrc12_gesture_names_match_every_tagstream(shared_data):
    # Tagstreams are tiny: check all 594 against the label table and the file names.
    for tagstream in sorted((shared_data / "MSRC12" / "data").glob("*.tagstream")):
        gesture = int(tagstream.name.split("_")[2].rstrip("A"))
        labels = {point.label for point in load_msrc12_action_points(tagstream)}
        assert labels <= {GESTURES[gesture]}, tagstream.name


# --- UTKinect ----------------------------------------------------------------------------


def test_utkinect_take_drops_repeated_frame_ids_keeping_the_first(shared_data):
    path = shared_data / UTKINECT
    raw = read_table(path, 61)

    track = load_utkinect(path)

    assert track.subject == "s01"
    assert track.n_frames == 560 - 15  # 15 repeated frame ids
    assert track.times[0] == 190 / 30
    ids = raw[:, 0]
    first = np.flatnonzero(np.r_[True, np.diff(ids) > 0])
    # The head (Kinect v1 joint 3) of each kept frame is the first row of its id.
    head = kinect_to_canonical(raw[first, 1 + 3 * 3 : 1 + 3 * 4])
    assert np.array_equal(track.joint("head"), head)


def test_utkinect_segments_follow_the_corrected_labels(shared_data):
    segments = utkinect_segments(shared_data / UTKINECT)

    labels = [s.label for s in segments]
    assert labels[:3] == ["walk", "sitDown", "standUp"]
    assert len(labels) == 10
    wave = segments[labels.index("waveHands")]
    assert 1834 / 30 <= wave.times[0] and wave.times[-1] <= 2064 / 30
    assert wave.source.endswith("#waveHands")


def test_utkinect_labels_skip_actions_that_were_not_performed(shared_data):
    folder = shared_data / "UTKinect_Action3D" / "joints"
    corrected = load_utkinect_labels(folder / "actionLabel_modified.txt")
    original = load_utkinect_labels(folder / "actionLabel.txt")

    assert len(corrected) == 20
    assert len(corrected["s10_e02"]) == 9  # "carry: NaN NaN": not performed
    assert "carry" not in [s.label for s in corrected["s10_e02"]]
    assert corrected["s01_e02"][0].last == 270 and original["s01_e02"][0].last == 192


# --- NATOPS ------------------------------------------------------------------------------


def test_natops_array_has_the_benchmark_shape(shared_data):
    X, y = load_natops_array(shared_data / NATOPS)

    assert X.shape == (180, 24, 51)
    names, counts = np.unique(y, return_counts=True)
    assert set(names) == {
        "I have command",
        "All clear",
        "Not clear",
        "Spread wings",
        "Fold wings",
        "Lock wings",
    }
    assert set(counts) == {30}


def test_natops_tracks_keep_hands_wrists_elbows_and_drop_thumbs(shared_data):
    X, y = load_natops_array(shared_data / NATOPS)

    tracks = load_natops(shared_data / NATOPS)

    assert len(tracks) == 180
    track = tracks[5]
    assert track.label == y[5]
    assert set(track.joint_names) == {
        f"{j}_{s}" for j in ("hand", "wrist", "elbow") for s in ("left", "right")
    }
    assert track.frame_rate == pytest.approx(20.0)
    assert np.array_equal(track.joint("hand_left"), X[5, 0:3].T)  # hand tip left = dims 1-3
    assert np.array_equal(track.joint("wrist_right"), X[5, 15:18].T)  # dims 16-18


# --- Kinect v2 ---------------------------------------------------------------------------


def test_kinect2_takes(shared_data):
    folder = shared_data / "LabanotationSuite_Kinect2_demos"
    raw = read_table(folder / KINECT2.split("/")[1], 101, sep=",")

    track = load_kinect2(folder / KINECT2.split("/")[1])

    assert track.n_frames == 154
    assert 29 < track.frame_rate < 31  # 100 ns ticks
    spine_shoulder = KINECT_V2_JOINTS.index("SpineShoulder")
    neck = raw[:, 1 + 4 * spine_shoulder : 4 + 4 * spine_shoulder]
    assert np.array_equal(track.joint("neck"), kinect_to_canonical(neck))


# --- load_any on the real folders --------------------------------------------------------


def test_load_any_recognises_each_dataset(shared_data):
    assert len(load_any(shared_data / "LabanotationSuite_Kinect2_demos")) == 6
    assert len(load_any(shared_data / NATOPS)) == 180
    assert load_any(shared_data / UTKINECT)[0].subject == "s01"
    assert load_any(shared_data / MSRC12_GOGGLES)[0].label == "G4 Goggles"


# --- bad files (synthetic) ---------------------------------------------------------------


def kinect_v1_row(time: float, *, skeleton: bool = True) -> list[float]:
    """An MSRC-12 row: every joint tracked at (0.5, 0.5, 2), or all zero (no skeleton)."""
    return [time, *([0.5, 0.5, 2.0, 1] if skeleton else [0, 0, 0, 0]) * 20]


def write_rows(path: Path, rows, sep: str = " ") -> Path:
    text = "".join(sep.join(str(v) for v in row) + "\n" for row in rows)
    if path.name.endswith(".xz"):
        path.write_bytes(lzma.compress(text.encode()))
    else:
        path.write_text(text)
    return path


def test_msrc12_untracked_joints_become_nan_never_zero(tmp_path):
    rows = [kinect_v1_row(0, skeleton=False), kinect_v1_row(33_000), kinect_v1_row(66_000)]
    rows[2][1 + 4 * 3 : 1 + 4 * 4] = [0.0, 0.0, 0.0, 0]  # head (joint 3) not tracked
    path = write_rows(tmp_path / "P1_1_4_p06.csv.xz", rows)

    track = load_msrc12(path)

    assert track.n_frames == 2  # the empty skeleton is dropped
    assert np.isnan(track.joint("head")[1]).all()
    assert track.tracked()[1].sum() == len(JOINTS) - 1


def corrupt(rows, frame: int, value) -> list:
    rows = [list(r) for r in rows]
    if value == "short":
        rows[frame] = rows[frame][:-1]
    else:
        rows[frame][5] = value
    return rows


@pytest.mark.parametrize(
    ("frame", "value", "problem"),
    [(1, "short", "80 values"), (2, "x1", "'x1', not a number"), (1, "nan", "not a finite")],
)
def test_msrc12_bad_rows_name_file_and_frame(tmp_path, frame, value, problem):
    rows = [kinect_v1_row(t) for t in (0, 33_000, 66_000)]
    path = write_rows(tmp_path / "P1_1_4_p06.csv", corrupt(rows, frame, value))

    with pytest.raises(RecordingError) as caught:
        load_msrc12(path)

    assert caught.value.frame == frame
    assert str(caught.value).startswith(f"{path}: frame {frame}: ")
    assert problem in str(caught.value)


def test_msrc12_time_going_backwards_names_the_row_in_the_file(tmp_path):
    rows = [kinect_v1_row(0, skeleton=False), kinect_v1_row(66_000), kinect_v1_row(33_000)]
    path = write_rows(tmp_path / "P1_1_4_p06.csv", rows)

    with pytest.raises(RecordingError, match="frame 2: timestamps must increase"):
        load_msrc12(path)


def test_msrc12_file_without_a_skeleton(tmp_path):
    path = write_rows(tmp_path / "P1_1_4_p06.csv", [kinect_v1_row(0, skeleton=False)])

    with pytest.raises(RecordingError, match="no frame has a skeleton"):
        load_msrc12(path)


def test_empty_and_missing_files(tmp_path):
    (tmp_path / "empty.csv").write_text("\n")

    with pytest.raises(RecordingError, match=r"empty\.csv: the file is empty"):
        load_msrc12(tmp_path / "empty.csv")
    with pytest.raises(RecordingError, match="does not exist"):
        load_utkinect(tmp_path / "absent.txt")


def test_tagstream_bad_tick_names_file_and_line(tmp_path):
    path = tmp_path / "P1_1_4_p06.tagstream"
    path.write_text("XQPCTick;Tag\r\n123;G4  Goggles\r\nabc;G4  Goggles\r\n")

    with pytest.raises(RecordingError, match=r"tagstream: line 3: 'abc' is not a tick"):
        load_msrc12_action_points(path)


def test_utkinect_frame_id_going_backwards(tmp_path):
    rows = [[i, *([0.5, 0.5, 2.0] * 20)] for i in (10, 12, 12, 11)]
    path = write_rows(tmp_path / "joints_s01_e01.txt", rows)

    with pytest.raises(RecordingError) as caught:
        load_utkinect(path)

    assert caught.value.frame == 3
    assert str(path) in str(caught.value)
    assert "frame id goes backwards" in str(caught.value)


def test_utkinect_bad_label_line(tmp_path):
    path = tmp_path / "actionLabel.txt"
    path.write_text("s01_e01\nwalk: 10 20\nsitDown 30 40\n")

    with pytest.raises(RecordingError, match=r"actionLabel\.txt: line 3: expected"):
        load_utkinect_labels(path)


def test_natops_wrong_dimension_count_names_the_case(tmp_path):
    good = ":".join(",".join(["0.1"] * 4) for _ in range(24)) + ":1.0"
    bad = ":".join(",".join(["0.1"] * 4) for _ in range(23)) + ":2.0"
    path = tmp_path / "x.ts"
    path.write_text(f"#1: I have command\n@dimensions 24\n@data\n{good}\n{bad}\n")

    with pytest.raises(RecordingError, match=r"x\.ts: case 1 \(line 5\) has 23 dimensions"):
        load_natops(path)


def test_kinect2_not_tracked_joint_is_nan_and_bad_rows_name_the_frame(tmp_path):
    rows = [[t, *([0.1, 0.2, 2.0, 2] * 25)] for t in (0, 333_333, 666_666)]
    rows[1][1 + 4 * 3 + 3] = 0  # Head (joint 3) not tracked in frame 1
    path = write_rows(tmp_path / "take.csv", [[*r, ""] for r in rows], sep=",")

    track = load_kinect2(path)

    assert np.isnan(track.joint("head")[1]).all() and not np.isnan(track.joint("head")[0]).any()

    path.write_text(path.read_text().replace("666666,0.1,", "666666,"))
    with pytest.raises(RecordingError, match=r"take\.csv: frame 2: 100 values"):
        load_kinect2(path)
