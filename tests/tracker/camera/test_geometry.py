"""The numeric pieces, without images: camera pose, flat estimator, Kalman filter, BlazePose fit."""

from __future__ import annotations

import ast
import math
import sys
from pathlib import Path

import numpy as np
import pytest

import tracker.camera
from recogniser.joints import JOINTS
from tracker.body import BodyMeasurement, BodyPose, CameraIntrinsics, canonical_to_camera
from tracker.camera.blazepose import fit_translation, landmarks_to_pose
from tracker.camera.camera_pose import CameraPose
from tracker.camera.flat_pose import FACE_HEIGHT_M, FlatPoseEstimator
from tracker.camera.kalman import ConstantVelocityKalman

TORSO = JOINTS.index("torso")


def pose_with_torso(canonical_torso) -> BodyPose:
    joints = np.full((len(JOINTS), 3), np.nan)
    joints[TORSO] = canonical_torso
    return BodyPose(0.0, joints, np.full((len(JOINTS), 2), np.nan), True)


def test_a_level_camera_facing_east_sees_a_person_east_of_it() -> None:
    """Camera 1.5 m up at (10 N, 20 E) facing east (yaw 90); the torso 4 m straight ahead
    and 0.5 m to the camera's right (= south) stands at (9.5 N, 24 E) on the ground."""
    camera = CameraPose(north=10.0, east=20.0, down=-1.5, yaw=90.0, pitch=0.0)
    # canonical: x right, y up, z towards the camera: 4 m ahead is z = -4
    position = camera.user_ned(pose_with_torso([0.5, -0.3, -4.0]))
    assert position == pytest.approx((9.5, 24.0, 0.0))
    point = camera.canonical_to_ned(np.array([0.5, -0.3, -4.0]))
    assert point == pytest.approx([9.5, 24.0, -1.5 + 0.3])  # 0.3 m below the camera


def test_a_camera_pitched_down_sees_the_ground_where_trigonometry_says() -> None:
    """Pitched 30° down from 2 m up: the optical axis meets the ground 2/tan(30°) ahead."""
    camera = CameraPose(north=0.0, east=0.0, down=-2.0, yaw=0.0, pitch=-30.0)
    distance = 2.0 / math.sin(math.radians(30.0))  # along the axis to the ground
    hit = camera.camera_to_ned(np.array([0.0, 0.0, distance]))
    assert hit == pytest.approx([2.0 / math.tan(math.radians(30.0)), 0.0, 0.0], abs=1e-9)
    # the camera's rotation is orthonormal and right-handed, and the inverse undoes it
    assert camera.rotation @ camera.rotation.T == pytest.approx(np.eye(3))
    assert np.linalg.det(camera.rotation) == pytest.approx(1.0)
    points = np.random.default_rng(0).normal(size=(5, 3))
    assert camera.ned_to_camera(camera.camera_to_ned(points)) == pytest.approx(points)


def test_the_position_is_unknown_without_torso_or_neck_and_from_the_neck_otherwise() -> None:
    camera = CameraPose(0.0, 0.0, -1.0, yaw=180.0, pitch=0.0, ground_down=0.2)
    assert camera.user_ned(BodyPose.lost(0.0)) is None
    joints = np.full((len(JOINTS), 3), np.nan)
    joints[JOINTS.index("neck")] = [0.0, 0.2, -3.0]  # 3 m ahead of a camera facing south
    pose = BodyPose(0.0, joints, np.full((len(JOINTS), 2), np.nan), True)
    assert camera.user_ned(pose) == pytest.approx((-3.0, 0.0, 0.2))


def test_camera_poses_parse_from_text_and_toml_and_refuse_bad_values(tmp_path) -> None:
    assert CameraPose.parse("1,2,-1.5,90,-10") == CameraPose(1, 2, -1.5, 90, -10)
    path = tmp_path / "camera.toml"
    path.write_text("[camera]\nnorth = 1\neast = 2\ndown = -1.5\nyaw = 90\npitch = -10\n")
    assert CameraPose.parse(str(path)) == CameraPose(1, 2, -1.5, 90, -10)
    with pytest.raises(ValueError, match="NORTH,EAST,DOWN,YAW,PITCH"):
        CameraPose.parse("1,2,3")
    with pytest.raises(ValueError, match="pitch"):
        CameraPose(0, 0, 0, 0, 120)
    with pytest.raises(ValueError, match="finite"):
        CameraPose(float("nan"), 0, 0)
    path.write_text("[camera]\nnorth = 1\n")
    with pytest.raises(ValueError, match="lacks east, down, yaw, pitch"):
        CameraPose.parse(str(path))


def project(k: CameraIntrinsics, point_camera: np.ndarray) -> np.ndarray:
    return np.array(
        [
            k.fx * point_camera[0] / point_camera[2] + k.cx,
            k.fy * point_camera[1] / point_camera[2] + k.cy,
        ]
    )


def test_the_flat_estimator_reads_depth_from_the_face_and_keeps_the_hand_on_its_ray() -> None:
    k = CameraIntrinsics()
    depth = 2.5
    head = np.array([0.1, -0.4, depth])  # camera frame
    face_px = k.fy * FACE_HEIGHT_M / depth
    hand_left = np.array([0.45, 0.0, depth - 0.3])
    m = BodyMeasurement(
        1.0,
        head=project(k, head),
        neck=project(k, head + [0.0, 0.184, 0.0]),
        hand_left=project(k, hand_left),
        face_height=face_px,
    )
    pose = FlatPoseEstimator(k).step(m)
    camera = canonical_to_camera(pose.joints)
    assert pose.tracked and pose.state == "tracking"
    assert camera[JOINTS.index("head")] == pytest.approx(head, abs=1e-9)
    assert np.isnan(pose.joints[JOINTS.index("hand_right")]).all()  # not measured: NaN
    hand = camera[JOINTS.index("hand_left")]
    assert project(k, hand) == pytest.approx(m.hand_left)  # on the measured pixel's ray
    assert hand[2] < camera[JOINTS.index("shoulder_left")][2]  # in front of the body
    assert pose.pixels[JOINTS.index("hand_left")] == pytest.approx(m.hand_left)
    # the arm's bones keep their lengths
    shoulder, elbow = camera[JOINTS.index("shoulder_left")], camera[JOINTS.index("elbow_left")]
    assert np.linalg.norm(elbow - shoulder) == pytest.approx(0.27)
    assert np.linalg.norm(hand - elbow) == pytest.approx(0.30)
    # a frame without the face (it coasts) holds the body; hands are never held
    coasting = FlatPoseEstimator(k)
    coasting.step(m)
    held = coasting.step(BodyMeasurement(1.1))
    assert held.state == "coasting"
    assert held.joints[JOINTS.index("head")] == pytest.approx(pose.joints[JOINTS.index("head")])
    assert np.isnan(held.joints[JOINTS.index("hand_left")]).all()
    assert not FlatPoseEstimator(k).step(BodyMeasurement(0.0)).tracked


def test_the_kalman_filter_is_consistent_on_its_own_model_and_learns_the_velocity():
    """Truth simulated from the filter's model (white-noise acceleration): the normalised
    estimation error squared averages the state's dimension (4) when P is right."""
    rng = np.random.default_rng(3)
    dt, q, r = 1 / 30, 400.0, 4.0
    kalman = ConstantVelocityKalman(2, q=q, r=r, initial_speed_std=100.0)
    F = np.block([[np.eye(2), dt * np.eye(2)], [np.zeros((2, 2)), np.eye(2)]])
    Q = q * np.block(
        [[dt**3 / 3 * np.eye(2), dt**2 / 2 * np.eye(2)], [dt**2 / 2 * np.eye(2), dt * np.eye(2)]]
    )
    truth = np.array([100.0, 200.0, 30.0, -12.0])
    nees = []
    for step in range(2000):
        if step:
            truth = F @ truth + rng.multivariate_normal(np.zeros(4), Q)
            kalman.predict(dt)
        kalman.update(truth[:2] + rng.normal(scale=np.sqrt(r), size=2))
        if step > 50:
            error = kalman.x - truth
            nees.append(error @ np.linalg.solve(kalman.P, error))
    assert np.mean(nees) == pytest.approx(4.0, rel=0.15)
    assert kalman.velocity == pytest.approx(truth[2:], abs=3 * np.sqrt(np.diag(kalman.P)[2:]).max())
    before = kalman.position_std.copy()
    kalman.predict(1.0)  # a dropped second widens the prediction
    assert (kalman.position_std > 3 * before).all()


def test_the_blazepose_translation_fit_recovers_a_known_placement() -> None:
    rng = np.random.default_rng(1)
    k = CameraIntrinsics()
    world = rng.normal(scale=0.3, size=(33, 3))  # a body-sized cloud about the hips
    t = np.array([0.2, -0.1, 2.7])
    pixels = np.array([project(k, p + t) for p in world])
    assert fit_translation(world, pixels, k, np.ones(33)) == pytest.approx(t, abs=1e-9)
    landmarks = np.column_stack([(pixels + 0.5) / [k.width, k.height], np.zeros(33), np.ones(33)])
    world4 = np.column_stack([world, np.ones(33)])
    landmarks[15, 3] = 0.1  # the left wrist unseen: wrist and hand not reported
    pose = landmarks_to_pose(0.0, landmarks, world4, k)
    assert pose.tracked
    neck = canonical_to_camera(pose.joints[JOINTS.index("neck")])
    assert neck == pytest.approx((world[11] + world[12]) / 2 + t, abs=1e-6)
    assert pose.pixels[JOINTS.index("neck")] == pytest.approx((pixels[11] + pixels[12]) / 2)
    assert np.isnan(pose.joints[JOINTS.index("wrist_left")]).all()
    assert np.isnan(pose.joints[JOINTS.index("hand_left")]).all()
    assert np.isfinite(pose.joints[JOINTS.index("hand_right")]).all()
    landmarks[:, 3] = 0.0
    assert not landmarks_to_pose(0.0, landmarks, world4, k).tracked


NUMPY_ONLY = ("kalman.py", "estimator.py", "flat_pose.py", "camera_pose.py", "evaluation.py")


def _imports(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names - set(sys.stdlib_module_names)


def test_opencv_stays_in_the_image_front_end_and_mediapipe_in_its_worker() -> None:
    folder = Path(tracker.camera.__file__).parent
    for name in NUMPY_ONLY:
        assert _imports(folder / name) <= {"numpy", "scipy", "recogniser"}, name
    assert _imports(folder / "blazepose_worker.py") <= {"numpy", "mediapipe"}
    for path in Path(tracker.camera.__file__).parents[1].rglob("*.py"):
        if path.parent != folder:
            assert "cv2" not in _imports(path), f"{path} imports cv2 outside tracker/camera"
        assert "mediapipe" not in _imports(path) or path.name == "blazepose_worker.py"
