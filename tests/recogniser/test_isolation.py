import numpy as np
import pytest

from recogniser.isolation import differential_entropy, isolate_body_part
from recogniser.joints import HANDS, JOINTS
from recogniser.normalise import body_yaw, normalise_path, rotate_about_vertical
from tracker.scripted_mime import scripted_session


def _still_person(n=45, raised_right=False, rng=None):
    rng = rng or np.random.default_rng(0)
    track, _ = scripted_session(behaviours=(), idle=(n / 30, n / 30), random_state=rng)
    positions = np.array(track.positions)
    if raised_right:
        torso = positions[:, JOINTS.index("torso")]
        positions[:, JOINTS.index("hand_right")] = torso + np.array([-0.15, 0.25, 0.3])
    return positions


def test_differential_entropy_of_a_gaussian():
    rng = np.random.default_rng(0)
    points = rng.normal(scale=0.1, size=(20000, 3))
    expected = 1.5 * np.log(2 * np.pi * np.e * (0.01 + 1e-4))
    assert abs(differential_entropy(points) - expected) < 0.02


def test_a_still_body_with_arms_at_rest_has_no_winner():
    assert isolate_body_part(_still_person(), JOINTS) is None


def test_a_raised_still_hand_is_a_winner_for_hover():
    part = isolate_body_part(_still_person(raised_right=True), JOINTS)
    assert part is not None and part.joint == "hand_right"


@pytest.mark.parametrize("candidates", [HANDS, HANDS[::-1]])
@pytest.mark.parametrize("moving", HANDS)
def test_the_moving_raised_hand_beats_the_still_raised_hand(moving, candidates):
    """Whichever hand moves, and wherever it is in the candidate list, it wins."""
    still = HANDS[1 - HANDS.index(moving)]
    positions = _still_person()
    t = np.linspace(0, 2 * np.pi, len(positions))
    torso = positions[:, JOINTS.index("torso")]
    positions[:, JOINTS.index(still)] = torso + np.array([-0.15, 0.25, 0.3])
    positions[:, JOINTS.index(moving)] = torso + np.column_stack(
        [0.15 + 0.2 * np.cos(t), 0.25 + 0 * t, 0.3 + 0.2 * np.sin(t)]
    )
    part = isolate_body_part(positions, JOINTS, candidates)
    assert part is not None and part.joint == moving


def test_whole_body_sway_cancels_relative_to_the_torso():
    positions = _still_person(raised_right=True)
    drift = np.linspace(0, 1.0, len(positions))[:, None, None] * np.array([1.0, 0.0, 0.5])
    swaying = positions + drift  # the person walks 1 m sideways while holding the hand still
    a = isolate_body_part(positions, JOINTS)
    b = isolate_body_part(swaying, JOINTS)
    assert abs(a.entropy - b.entropy) < 1e-9


def test_untracked_frames_do_not_count_as_active():
    positions = _still_person(raised_right=True)
    positions[::3, JOINTS.index("hand_right")] = np.nan  # a third of the frames lost
    assert isolate_body_part(positions, JOINTS, min_active_fraction=0.9) is None
    assert isolate_body_part(positions, JOINTS, min_active_fraction=0.6).joint == "hand_right"


@pytest.mark.parametrize("missing", ["torso", "neck", "shoulders"])
def test_the_body_frame_falls_back_to_the_joints_the_data_has(missing):
    """Shoulder centre, else neck, else torso: chosen from the frames, not from the names."""
    positions = _still_person(raised_right=True)
    gone = ("shoulder_left", "shoulder_right") if missing == "shoulders" else (missing,)
    for joint in gone:
        positions[:, JOINTS.index(joint)] = np.nan  # listed, never sent
    part = isolate_body_part(positions, JOINTS)
    assert part is not None and part.joint == "hand_right"
    assert np.isfinite(part.path).all()


def test_scale_floor_keeps_a_still_path_small():
    rng = np.random.default_rng(0)
    tremor = rng.normal(scale=0.01, size=(32, 3))
    assert np.abs(normalise_path(tremor, 0.15)).max() < 0.5
    gesture = np.linspace(0, 0.4, 32)[:, None] * [0.0, 1.0, 0.0]
    assert np.isclose(np.ptp(normalise_path(gesture, 0.15)[:, 1]), 1.0)


def test_body_yaw_is_undone():
    left, right = np.array([[0.18, 0.3, 0.0]]), np.array([[-0.18, 0.3, 0.0]])
    yaw = 0.7
    turned_left, turned_right = (
        rotate_about_vertical(left, -yaw),
        rotate_about_vertical(right, -yaw),
    )
    assert np.isclose(body_yaw(turned_left, turned_right), yaw)
    restored = rotate_about_vertical(
        turned_left - turned_right, body_yaw(turned_left, turned_right)
    )
    np.testing.assert_allclose(restored[0], [0.36, 0.0, 0.0], atol=1e-12)
