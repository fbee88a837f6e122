"""The thesis front end's hands stay on the person: a static skin-coloured patch beside
them, a region out of an arm's reach, the far side of the body are never said to be hands;
a hand it cannot vouch for is said lost (NaN), not guessed."""

from __future__ import annotations

import numpy as np
import pytest

from tracker.camera.front_end import FrontEnd
from tracker.camera.hands import ARM_REACH, SHOULDER_OFFSET, HandTracker
from tracker.camera.static_skin import StaticSkin

cv2 = pytest.importorskip("cv2")


def _face_colour(frames) -> np.ndarray:
    """The mean BGR of the middle of the first detected face (a skin colour of this clip)."""
    from tracker.camera.face import load_cascade

    gray = cv2.cvtColor(frames[0], cv2.COLOR_BGR2GRAY)
    x, y, w, h = load_cascade().detectMultiScale(gray, minSize=(60, 60))[0]
    return frames[0][y + h // 3 : y + 2 * h // 3, x + w // 3 : x + 2 * w // 3].mean(axis=(0, 1))


def _with_patch(frames, box, colour) -> list[np.ndarray]:
    x, y, w, h = box
    patched = []
    for frame in frames:
        frame = frame.copy()
        frame[y : y + h, x : x + w] = colour.astype(np.uint8)
        patched.append(frame)
    return patched


def _said_hands(frames) -> list[np.ndarray]:
    front = FrontEnd()
    points = []
    for i, frame in enumerate(frames):
        m = front.process(frame, i / 30).measurement
        points += [p for p in (m.hand_left, m.hand_right) if np.isfinite(p).all()]
    return points


@pytest.mark.parametrize("name", ["book", "school"])
def test_the_skin_coloured_monitor_beside_the_person_is_never_a_hand(asl_clip, name) -> None:
    """A monitor glows skin-coloured at the frame's left edge, within an arm's reach of the
    woman's right shoulder (3.2 face heights): the right hand was said on it in 68 (book)
    and 69 (school) frames, the arm drawn across to it. It is static skin now."""
    _, frames = asl_clip(name)
    on_monitor = [p for p in _said_hands(frames) if p[0] < 90]
    assert len(on_monitor) <= 1


def test_a_static_skin_patch_beside_the_person_never_becomes_a_hand(asl_clip) -> None:
    """A face-coloured 70x70 patch (a lamp, a poster, a monitor's glow) at the person's
    side, within an arm's reach of the shoulder, at hand height: no hand is said on it,
    while the person's own hands are still said elsewhere."""
    _, frames = asl_clip("again")
    colour = _face_colour(frames)
    box = (40, 230, 70, 70)  # left of the person, chest height (x, y, w, h)
    points = _said_hands(_with_patch(frames, box, colour))
    x, y, w, h = box
    on_patch = [p for p in points if x - 10 <= p[0] <= x + w + 10 and y - 10 <= p[1] <= y + h + 10]
    assert not on_patch, f"{len(on_patch)} hands said on the patch"
    assert len(points) >= 0.5 * len(frames)  # the real hands are still said


def test_the_patch_is_learnt_as_static_skin_and_a_hand_held_still_is_not() -> None:
    static = StaticSkin()
    likelihood = np.zeros((120, 160), np.uint8)
    likelihood[10:30, 10:30] = 200  # skin-coloured furniture
    likelihood[60:80, 100:120] = 200  # a hand held still (a hover), tracked at (110, 70)
    still = np.zeros_like(likelihood)
    for i in range(30):
        mask = static.update(likelihood, still, [np.array([110.0, 70.0])], 20.0, i / 30)
    assert (mask[10:30, 10:30] > 0).all()
    assert (mask[60:80, 100:120] == 0).all()


def _assign(tracker, proposals, neck=(320.0, 200.0), face=60.0, time=0.0):
    proposals = np.asarray(proposals, float)
    return tracker.update(proposals, np.asarray(neck), face, time, np.ones(len(proposals)))


def test_a_hand_is_never_beyond_an_arm_from_its_shoulder_nor_across_the_body() -> None:
    face, neck = 60.0, np.array([320.0, 200.0])
    right_shoulder = neck + face * np.array([-SHOULDER_OFFSET[0], SHOULDER_OFFSET[1]])
    beyond = right_shoulder + [-(ARM_REACH + 0.3) * face, 0.0]  # out of the right arm's reach
    hands = _assign(HandTracker(), [beyond])
    assert np.isnan(hands.right).all() and np.isnan(hands.left).all()
    within = right_shoulder + [-0.5 * face, (ARM_REACH - 1.0) * face]  # hanging
    hands = _assign(HandTracker(), [within])
    assert hands.right == pytest.approx(within)
    # the far end of the other arm (2.5 faces across the midline) is not the left hand
    tracker = HandTracker()
    _assign(tracker, [neck + [1.5 * face, 1.5 * face]])  # the left hand, on its side
    hands = _assign(tracker, [neck + [-2.5 * face, 1.5 * face]], time=0.1)
    assert np.isnan(hands.left).all()


def test_an_untracked_hand_is_not_picked_up_in_front_of_the_chest_middle() -> None:
    """Either hand may be there: with one hand out of view, the other's track took it."""
    face, neck = 60.0, np.array([320.0, 200.0])
    hands = _assign(HandTracker(), [neck + [0.2 * face, 1.5 * face]])
    assert np.isnan(hands.left).all() and np.isnan(hands.right).all()
    hands = _assign(HandTracker(), [neck + [1.2 * face, 1.5 * face]])
    assert np.isfinite(hands.left).all()


def test_a_handheld_camera_under_fairy_lights_says_no_hands(video_dir) -> None:
    """slp_pose_signing/test_video: a selfie under warm lights, the camera moving: the whole
    frame is foreground and skin-coloured, motion cannot tell hands from background (both
    hands were on the lights in every frame looked at). The face is still tracked."""
    path = video_dir / "slp_pose_signing" / "test_video.mp4"
    if not path.is_file():
        pytest.skip(f"missing clip {path}")
    capture = cv2.VideoCapture(str(path))
    front, said, faces, i = FrontEnd(), 0, 0, 0
    ok, frame = capture.read()
    while ok:
        result = front.process(frame, i / 30)
        m = result.measurement
        faces += int(not result.lost)
        if i >= 5:  # the first frames: MOG2 knows no background yet
            said += int(np.isfinite(m.hand_left).all()) + int(np.isfinite(m.hand_right).all())
        ok, frame = capture.read()
        i += 1
    capture.release()
    assert faces >= 0.9 * i
    assert said <= 0.15 * 2 * i  # before: both hands in 98 % of frames (issue 17)
