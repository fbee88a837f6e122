"""The body frame is decided from the data of each window, whatever joints a tracker lists."""

import numpy as np
import pytest

from recogniser.body_frame import Offsets, body_frame
from recogniser.joints import HANDS, JOINTS
from tracker.scripted_mime import scripted_session


def _person(turn: float = 0.0):
    track, _ = scripted_session(behaviours=(), idle=(2.0, 2.0), random_state=0)
    positions = np.array(track.positions)
    c, s = np.cos(turn), np.sin(turn)
    centre = positions[:, JOINTS.index("torso")].mean(axis=0)
    # Turn the whole person by ``turn`` about the vertical through their torso.
    rotation = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    return (positions - centre) @ rotation.T + centre


def test_a_hanging_arm_is_at_elevation_minus_one_and_a_level_reach_at_zero():
    positions = _person()
    body = body_frame(positions, JOINTS, HANDS, 0.8)
    assert body.reference == "shoulders"
    assert np.median(body.hands["hand_right"].elevation) < -0.8  # the scripted arms hang
    shoulder = positions[:, JOINTS.index("shoulder_right")]
    positions[:, JOINTS.index("hand_right")] = shoulder + [0.0, 0.0, 0.5]  # straight ahead
    ahead = body_frame(positions, JOINTS, HANDS, 0.8)
    hand = ahead.hands["hand_right"]
    assert np.allclose(hand.elevation, 0.0, atol=0.05)
    assert np.allclose(hand.reach * ahead.arm, 0.5, atol=0.03)  # in arm lengths


@pytest.mark.parametrize("turn", [0.0, 0.7, -0.6])
def test_the_body_frame_undoes_the_persons_turn(turn):
    straight = body_frame(_person(), JOINTS, HANDS, 0.8)
    turned = body_frame(_person(turn), JOINTS, HANDS, 0.8)
    np.testing.assert_allclose(
        turned.hands["hand_left"].path, straight.hands["hand_left"].path, atol=1e-6
    )
    assert turned.yaw - straight.yaw == pytest.approx(turn, abs=1e-6)


def test_without_shoulders_the_neck_then_the_torso_stand_in_at_the_measured_offset():
    positions = _person()
    offsets = Offsets()
    full = body_frame(positions, JOINTS, HANDS, 0.8, offsets)  # measures the offsets
    no_shoulders = positions.copy()
    no_shoulders[:, [JOINTS.index("shoulder_left"), JOINTS.index("shoulder_right")]] = np.nan
    by_neck = body_frame(no_shoulders, JOINTS, HANDS, 0.8, offsets)
    assert by_neck.reference == "neck"
    # The stand-in's offset is this person's median: the same place, give or take the
    # tracking noise of one joint against the mean of two.
    error = by_neck.hands["hand_right"].path - full.hands["hand_right"].path
    assert np.abs(np.median(error, axis=0)).max() < 0.01
    no_neck = no_shoulders.copy()
    no_neck[:, JOINTS.index("neck")] = np.nan
    by_torso = body_frame(no_neck, JOINTS, HANDS, 0.8, offsets)
    assert by_torso.reference == "torso"
    error = by_torso.hands["hand_right"].path - full.hands["hand_right"].path
    assert np.abs(np.median(error, axis=0)).max() < 0.01
    nothing = no_neck.copy()
    nothing[:, JOINTS.index("torso")] = np.nan
    assert body_frame(nothing, JOINTS, HANDS, 0.8, offsets).reference is None


def test_the_reference_is_chosen_by_coverage_in_the_window_not_by_the_names_listed():
    positions = _person()
    positions[: len(positions) // 2, JOINTS.index("shoulder_left")] = np.nan  # half the frames
    body = body_frame(positions, JOINTS, HANDS, 0.8)
    assert body.reference == "neck"
    assert body.since(len(positions) // 2 + 1).coverage == 1.0  # the newer half has the neck
