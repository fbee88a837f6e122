"""The thesis pose estimator and its peers on measurements of a recorded person."""

import numpy as np
import pytest

from recogniser.joints import JOINTS
from tracker.body import BodyMeasurement, BodyPose, CameraIntrinsics
from tracker.thesis import ThesisPoseEstimator
from tracker.thesis.baselines import (
    ConstantVelocityEstimator,
    PriorOnlyEstimator,
    fit_constant_velocity,
)
from tracker.thesis.projection import CameraSampler
from tracker.thesis.simulate import (
    MeasurementNoise,
    recorded_view,
    simulate_measurements,
    view_sequence,
)
from tracker.thesis.split import load_msrc12_subjects

J = {name: i for i, name in enumerate(JOINTS)}
ARM = [J[f"{j}_{s}"] for s in ("left", "right") for j in ("elbow", "wrist", "hand")]


@pytest.fixture(scope="module")
def held_out(msrc12):
    """A held-out person (p16), seen by a random camera: measurements and true joints."""
    track = load_msrc12_subjects(msrc12, ["p16"], limit_per_subject=1)[0]
    rng = np.random.default_rng(11)
    viewed = view_sequence(track, CameraIntrinsics(), CameraSampler(), rng)
    measurements = simulate_measurements(viewed, CameraIntrinsics(), MeasurementNoise(), rng)
    return measurements[:240], viewed.joints[:240]


def _run(estimator, measurements) -> list[BodyPose]:
    return [estimator.step(m) for m in measurements]


@pytest.mark.parametrize("readout", ["prior", "filter"])
def test_the_thesis_estimator_follows_the_person(small_model, held_out, readout):
    measurements, truth = held_out
    estimator = ThesisPoseEstimator(
        small_model, particles=30, readout=readout, random_state=0, measurement_noise=4.0
    )
    poses = _run(estimator, measurements)
    assert all(p.tracked for p in poses)
    joints = np.stack([p.joints for p in poses])
    assert np.isfinite(joints[:, [J["head"], J["neck"], J["torso"]]]).all()
    # z < 0: in front of the camera, metres away
    assert np.all((joints[:, J["neck"], 2] < -1.0) & (joints[:, J["neck"], 2] > -6.0))
    # the measured points come out where they were measured (4 px noise)
    pixels = np.stack([p.pixels for p in poses])
    measured = np.stack([m.head for m in measurements])
    assert np.nanmedian(np.linalg.norm(pixels[:, J["head"]] - measured, axis=1)) < 6.0
    # and the body is about right: neck-relative joints within 25 cm on average
    relative = (joints - joints[:, J["neck"] : J["neck"] + 1]) - (
        truth - truth[:, J["neck"] : J["neck"] + 1]
    )
    assert np.nanmean(np.linalg.norm(relative, axis=2)) < 0.25


def test_the_same_seed_gives_the_same_poses(small_model, held_out):
    measurements, _ = held_out
    first = _run(ThesisPoseEstimator(small_model, particles=20, random_state=3), measurements[:50])
    again = _run(ThesisPoseEstimator(small_model, particles=20, random_state=3), measurements[:50])
    pairs = zip(first, again, strict=True)
    assert all(np.array_equal(a.joints, b.joints, equal_nan=True) for a, b in pairs)


def test_nothing_measured_is_never_tracked(small_model):
    estimator = ThesisPoseEstimator(small_model, particles=10, random_state=0)
    pose = estimator.step(BodyMeasurement(0.0, hand_left=np.array([300.0, 300.0])))
    assert not pose.tracked and pose.state == "no face"
    assert np.isnan(pose.joints).all() and np.isnan(pose.pixels).all()


def test_a_lost_face_coasts_then_loses_the_person_and_recovers(small_model, held_out):
    measurements, _ = held_out
    estimator = ThesisPoseEstimator(small_model, particles=20, random_state=0, lost_after=0.5)
    for m in measurements[:30]:
        estimator.step(m)
    t0 = measurements[29].time
    states = []
    for k in range(1, 31):  # one second with no measurement at all
        pose = estimator.step(BodyMeasurement(t0 + k / 30))
        states.append(pose.state)
        assert pose.tracked == (pose.state == "coasting")
        assert pose.tracked or np.isnan(pose.joints).all()
        if pose.tracked:
            assert np.isfinite(pose.joints[[J["head"], J["neck"]]]).all()
    assert states[0] == "coasting" and states[-1] == "lost"
    assert states.index("lost") == 15  # after 0.5 s at 30 frames/s
    later = [
        BodyMeasurement(
            t0 + 2 + (m.time - measurements[0].time), m.head, m.neck, m.hand_left, m.hand_right
        )
        for m in measurements[:10]
    ]
    assert all(p.tracked for p in _run(estimator, later))


def test_an_arm_unseen_for_long_is_not_reported(small_model, held_out):
    measurements, _ = held_out
    estimator = ThesisPoseEstimator(small_model, particles=20, random_state=0, arm_lost_after=1.0)
    no_left = [
        BodyMeasurement(m.time, m.head, m.neck, hand_right=m.hand_right) for m in measurements[:90]
    ]
    poses = _run(estimator, no_left)
    left = [J["elbow_left"], J["wrist_left"], J["hand_left"]]
    assert all(np.isnan(p.joints[left]).all() for p in poses)  # never seen: never reported
    assert np.isfinite(poses[-1].joints[J["shoulder_left"]]).all()
    seen = [p for p, m in zip(poses, no_left, strict=True) if np.isfinite(m.hand_right).all()]
    assert np.isfinite(seen[-1].joints[J["hand_right"]]).all()


def test_bad_measurements_are_refused_or_dropped(small_model, held_out):
    measurements, _ = held_out
    estimator = ThesisPoseEstimator(small_model, particles=10, random_state=0)
    estimator.step(measurements[0])
    with pytest.raises(ValueError, match="head"):
        estimator.step(BodyMeasurement(1.0, head=np.array([1.0, 2.0, 3.0])))
    with pytest.raises(ValueError, match="time"):
        estimator.step(BodyMeasurement(float("nan"), head=np.array([1.0, 2.0])))
    m = measurements[1]
    half = BodyMeasurement(m.time, m.head, m.neck, np.array([np.inf, 3.0]), np.array([np.nan, 1]))
    pose = estimator.step(half)  # partly invalid points are not measured, nothing breaks
    assert pose.tracked and np.isfinite(pose.joints[J["neck"]]).all()
    with pytest.raises(ValueError, match="noise"):
        ThesisPoseEstimator(small_model, measurement_noise=-1.0)
    with pytest.raises(ValueError, match="readout"):
        ThesisPoseEstimator(small_model, readout="mode")


def test_time_running_backwards_restarts(small_model, held_out):
    measurements, _ = held_out
    estimator = ThesisPoseEstimator(small_model, particles=10, random_state=0)
    _run(estimator, measurements[:20])
    pose = estimator.step(measurements[0])  # a replay started again
    assert pose.tracked and np.isfinite(pose.joints[J["head"]]).all()


def test_another_camera_resolution_gives_the_same_pose(small_model, held_out):
    measurements, _ = held_out
    full = CameraIntrinsics()
    half = full.scaled(320, 240)

    def halved(m):
        scale = lambda p: (np.asarray(p) + 0.5) / 2 - 0.5  # noqa: E731
        return BodyMeasurement(
            m.time, scale(m.head), scale(m.neck), scale(m.hand_left), scale(m.hand_right)
        )

    a = _run(ThesisPoseEstimator(small_model, particles=20, random_state=5), measurements[:40])
    b = _run(
        ThesisPoseEstimator(small_model, half, particles=20, random_state=5, measurement_noise=5.0),
        [halved(m) for m in measurements[:40]],
    )
    assert np.allclose(a[-1].joints, b[-1].joints, equal_nan=True, atol=1e-6)
    assert np.allclose((a[-1].pixels + 0.5) / 2 - 0.5, b[-1].pixels, equal_nan=True, atol=1e-6)


def test_the_peers_run_on_the_same_measurements(small_model, held_out, msrc12):
    measurements, truth = held_out
    train = load_msrc12_subjects(msrc12, ["p01"], limit_per_subject=2)
    cv_model = fit_constant_velocity(
        train, small_model.intrinsics, CameraSampler(), np.random.default_rng(0)
    )
    assert 0.15 < cv_model.head_neck < 0.25 and 0.2 < cv_model.upper_arm < 0.35
    for estimator in (
        PriorOnlyEstimator(small_model, measurement_noise=4.0),
        ConstantVelocityEstimator(cv_model, small_model.intrinsics, measurement_noise=4.0),
    ):
        joints = np.stack([p.joints for p in _run(estimator, measurements)])
        error = np.linalg.norm(joints - truth, axis=2)
        assert np.nanmean(error[:, J["head"]]) < 0.6  # metres: depth from scale only
        assert np.isfinite(joints[:, J["neck"]]).all()


def test_the_kinects_own_view_projects_the_recording(msrc12):
    track = load_msrc12_subjects(msrc12, ["p16"], limit_per_subject=1)[0]
    viewed = recorded_view(track, CameraIntrinsics())
    assert np.allclose(viewed.joints, track.positions, equal_nan=True)
    head = viewed.pixels[:, J["head"]]
    assert np.nanmedian(head[:, 1]) < 240  # the head is in the upper half of the picture


@pytest.mark.filterwarnings("ignore:invalid value encountered")  # the NaN planted below
def test_a_broken_filter_loses_one_frame_and_recovers(small_model, held_out):
    measurements, _ = held_out
    estimator = ThesisPoseEstimator(small_model, particles=10, random_state=0)
    _run(estimator, measurements[:5])
    estimator.filters["right"].covariances[:] = np.nan  # as if the arithmetic had failed
    pose = estimator.step(measurements[5])
    assert not pose.tracked and pose.state == "lost" and np.isnan(pose.joints).all()
    assert all(p.tracked for p in _run(estimator, measurements[6:12]))
    assert np.isfinite(estimator.filters["right"].covariances).all()
