"""Pose priors: the person frame, mirrored arms, retargeting, Poisson disk coverage, views."""

import numpy as np
import pytest
from scipy.spatial.distance import cdist, pdist

from recogniser.joints import JOINTS
from tracker.body import CameraIntrinsics
from tracker.thesis.layout import ARM_JOINTS, STATE_DIM, canonical_names, from_state
from tracker.thesis.priors import (
    ARM_BONES,
    BONE_GROUPS,
    BodyScales,
    arm_poses,
    person_frame,
    poisson_disk_subsample,
    project_arms,
    retarget,
)
from tracker.thesis.projection import CameraSampler
from tracker.thesis.split import TEST_SUBJECTS, TRAIN_SUBJECTS, load_msrc12_subjects

J = {name: i for i, name in enumerate(JOINTS)}


@pytest.fixture(scope="module")
def sequence(msrc12):
    return load_msrc12_subjects(msrc12, ["p01"], limit_per_subject=1)[0]


def test_the_split_is_fixed_and_disjoint():
    assert set(TRAIN_SUBJECTS).isdisjoint(TEST_SUBJECTS)
    assert len(TRAIN_SUBJECTS) == len(TEST_SUBJECTS) == 15
    assert TRAIN_SUBJECTS[0] == "p01" and TEST_SUBJECTS[-1] == "p30"


def test_the_person_frame_faces_the_person_along_z(sequence):
    # turn the recording 40 degrees and move it: the person frame must undo both
    angle = np.radians(40)
    R = np.array([[np.cos(angle), 0, np.sin(angle)], [0, 1, 0], [-np.sin(angle), 0, np.cos(angle)]])
    moved = sequence.positions @ R.T + [1.0, 0.2, -3.0]
    frame = person_frame(moved)
    line = frame[:, J["shoulder_left"]] - frame[:, J["shoulder_right"]]
    heading = np.degrees(np.arctan2(-line[:, 2], line[:, 0]))
    assert abs(np.median(heading)) < 1e-6
    assert np.allclose(np.median(frame[:, J["torso"]], axis=0), 0, atol=1e-9)
    assert np.allclose(frame, person_frame(sequence.positions), atol=1e-9)


def test_the_left_arm_becomes_a_mirrored_right_arm(sequence):
    frame = person_frame(sequence.positions)
    arms = arm_poses(frame)
    assert arms.shape == (2, sequence.n_frames, len(ARM_JOINTS), 3)
    left_hand = frame[:, J["hand_left"]]
    assert np.allclose(arms[1, :, ARM_JOINTS.index("hand")], left_hand * [-1, 1, 1])
    assert np.allclose(arms[0, :, ARM_JOINTS.index("hand")], frame[:, J["hand_right"]])
    # a right shoulder is at negative x (the person's right) in both
    assert np.nanmedian(arms[:, :, ARM_JOINTS.index("shoulder"), 0]) < -0.1
    assert canonical_names("left")[ARM_JOINTS.index("elbow")] == "elbow_left"


def test_retargeting_scales_each_bone_by_its_group(sequence):
    arms = arm_poses(person_frame(sequence.positions))[0]
    arms = arms[np.isfinite(arms).all(axis=(1, 2))][:100]
    scales = BodyScales().sample(len(arms), np.random.default_rng(0))
    out = retarget(arms, scales)
    index = {name: i for i, name in enumerate(ARM_JOINTS)}
    for joint, parent, group in ARM_BONES:
        before = np.linalg.norm(arms[:, index[joint]] - arms[:, index[parent]], axis=1)
        after = np.linalg.norm(out[:, index[joint]] - out[:, index[parent]], axis=1)
        assert np.allclose(after, before * scales[:, BONE_GROUPS.index(group)])
    assert np.allclose(out[:, index["torso"]], arms[:, index["torso"]])
    assert 0.85 * 0.92 <= scales.min() and scales.max() <= 1.15 * 1.08


def test_poisson_disk_keeps_points_apart_and_covers_the_rest():
    rng = np.random.default_rng(1)
    points = np.vstack([rng.normal(0, 0.05, (2000, 3)), rng.uniform(-1, 1, (300, 3))])
    kept = poisson_disk_subsample(points, 0.1, rng)
    assert 10 < len(kept) < len(points)
    assert pdist(points[kept]).min() > 0.1
    assert cdist(points, points[kept]).min(axis=1).max() <= 0.1
    # the dense cluster no longer outweighs the sparse background
    dense = np.linalg.norm(points[kept], axis=1) < 0.1
    assert dense.mean() < 0.2


def test_views_keep_the_face_in_the_picture(sequence):
    arms = arm_poses(person_frame(sequence.positions))[0][::10]
    arms = arms[np.isfinite(arms).all(axis=(1, 2))]
    intrinsics = CameraIntrinsics()
    (states,) = project_arms(
        arms,
        intrinsics.matrix,
        210.0,
        CameraSampler(),
        np.random.default_rng(2),
        image_size=(640, 480),
    )
    assert states.shape[1] == STATE_DIM and len(states) > 0.8 * len(arms)
    pixels, depth = from_state(states, 210.0)
    face = pixels[:, :2]
    assert np.all((face >= 20) & (face <= [619, 459]))
    assert np.all((depth > 1.0) & (depth < 5.0))
