"""The image front end on real webcam frames (held-out intel_asl_gestures clips)."""

from __future__ import annotations

import numpy as np
import pytest

from tracker.camera.evaluation import ASL_HELD_OUT
from tracker.camera.face import FaceState, FaceTracker, load_cascade
from tracker.camera.front_end import FrontEnd
from tracker.camera.skin import SkinModel

cv2 = pytest.importorskip("cv2")


def run_front_end(frames, fps: float = 30.0):
    front = FrontEnd()
    return [front.process(frame, i / fps) for i, frame in enumerate(frames)]


@pytest.mark.parametrize("name", ["again", "hungry", "yes"])
def test_the_face_is_found_and_the_head_is_on_it(asl_clip, name: str) -> None:
    assert name in ASL_HELD_OUT
    _, frames = asl_clip(name)
    results = run_front_end(frames)
    measured = np.array([r.measurement.has_face for r in results])
    assert measured.mean() >= 0.9, f"{name}: face measured in {measured.mean():.0%} of frames"
    # An independent check: a full-resolution Haar search at OpenCV's defaults, every 15th
    # frame; the tracked head (searched near its prediction, Kalman-filtered) is on that face.
    cascade = load_cascade()
    checked = 0
    for i in range(5, len(frames), 15):
        m = results[i].measurement
        if not m.has_face:
            continue
        faces = cascade.detectMultiScale(cv2.cvtColor(frames[i], cv2.COLOR_BGR2GRAY))
        if len(faces) == 0:
            continue
        centres = faces[:, :2] + faces[:, 2:] / 2
        nearest = int(np.argmin(np.linalg.norm(centres - m.head, axis=1)))
        assert np.linalg.norm(centres[nearest] - m.head) <= 0.2 * faces[nearest, 3], (name, i)
        assert m.face_height == pytest.approx(faces[nearest, 3], rel=0.25), (name, i)
        # the neck is below the face, 1.15 face heights under its centre (the thesis's rule)
        assert m.neck[1] - m.head[1] == pytest.approx(1.15 * m.face_height, rel=1e-6)
        checked += 1
    assert checked >= 3


@pytest.mark.parametrize("name", ["again", "student"])
def test_hands_are_proposed_on_their_own_side_at_the_chest_then_hanging(asl_clip, name) -> None:
    """These signs are made with both hands at the chest; the clip ends with the arms down."""
    _, frames = asl_clip(name)
    results = run_front_end(frames)
    both = [
        r
        for r in results
        if not r.lost and np.isfinite(r.measurement.hand_left).all()
        if np.isfinite(r.measurement.hand_right).all()
    ]
    assert len(both) >= 0.8 * len(results)
    # The subject's left hand is on the image's right of their right hand.
    left_of = [r.measurement.hand_left[0] > r.measurement.hand_right[0] for r in both]
    assert np.mean(left_of) >= 0.95

    def below_neck(r) -> np.ndarray:
        m = r.measurement
        hands = np.array([m.hand_left[1], m.hand_right[1]])
        return (hands - r.face.neck[1]) / r.face.box[3]

    middle = [below_neck(r) for r in both if len(frames) / 3 <= r.measurement.time * 30]
    middle = middle[: len(middle) // 2]
    assert np.median(middle) == pytest.approx(1.0, abs=1.0)  # at the chest: 0-2 faces down
    end = [below_neck(r) for r in results[-5:] if not r.lost]
    assert np.min(end) >= 2.0  # hanging: more than two face heights below the neck
    # Hand proposals are never on the face.
    for r in both:
        x, y, w, h = r.face.box
        for hand in (r.measurement.hand_left, r.measurement.hand_right):
            assert not (x <= hand[0] <= x + w and y <= hand[1] <= y + h)


def test_the_skin_model_learns_the_face_colour_and_rejects_the_wall(asl_clip) -> None:
    _, frames = asl_clip("again")
    tracker, skin = FaceTracker(), SkinModel()
    for i, frame in enumerate(frames[:20]):
        face = tracker.update(cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY), i / 30)
        if face.measured:
            skin.update(cv2.cvtColor(frame, cv2.COLOR_BGR2Lab), face.box)
    assert skin.learnt
    lab = cv2.cvtColor(frames[20], cv2.COLOR_BGR2Lab)
    likelihood = skin.back_project(lab)
    x, y, w, h = face.box.astype(int)
    on_face = likelihood[y + h // 4 : y + 3 * h // 4, x + w // 4 : x + 3 * w // 4]
    wall = likelihood[20:80, 420:620]  # the white wall right of the person, top of frame
    assert np.median(on_face) >= 150
    assert np.median(wall) <= 20


def test_a_face_moving_faster_than_its_search_region_is_found_again_in_the_full_frame(
    asl_clip,
) -> None:
    """A jump of half the frame (a cut, a camera bump): the face coasts, is lost, is found."""
    _, frames = asl_clip("yes")
    tracker = FaceTracker(coast_s=0.2)
    states = []
    for i, frame in enumerate(frames[:40]):
        if i >= 20:
            frame = np.roll(frame, -200, axis=1)  # the person jumps 200 px to the left
        states.append(tracker.update(cv2.cvtColor(frame, cv2.COLOR_BGR2GRAY), i / 30).state)
    assert states[19] is FaceState.TRACKING
    assert FaceState.COASTING in states[20:24] and FaceState.SEARCHING in states[20:30]
    assert states[-1] is FaceState.TRACKING
