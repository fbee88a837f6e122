"""Enrolment: a person's takes become examples of the behaviour they were asked for, for their
model only; takes that show nothing are refused, saying why."""

import numpy as np
import pytest

from recogniser.enrolment import EnrolmentError, Examples, Take, enrol, with_examples
from recogniser.joints import JOINTS
from recogniser.streaming import DecisionMaker
from tracker.scripted_mime import scripted_session

REST = np.array([-0.22, -0.28, 0.05])


def _person_with(path_of_t, seconds=14.0, seed=21):
    """A still scripted person whose right hand follows ``path_of_t(t)`` (relative to the
    torso) from 3 s to 3 + 6 s, and rests otherwise."""
    track, _ = scripted_session(behaviours=(), idle=(seconds, seconds), random_state=seed)
    positions = np.array(track.positions)
    torso = positions[:, JOINTS.index("torso")]
    t = track.times - track.times[0]
    inside = (t >= 3.0) & (t < 9.0)
    path = np.repeat(REST[None], len(t), 0)
    path[inside] = path_of_t(t[inside] - 3.0)
    positions[:, JOINTS.index("hand_right")] = torso + path
    return type(track)(track.times, positions, track.joint_names), float(track.times[0])


def _zigzag(t):
    """A vertical zigzag in front of the chest: up and down 12 cm at 1 Hz."""
    return np.column_stack(
        [np.full_like(t, -0.15), 0.2 + 0.06 * np.sin(2 * np.pi * t), np.full_like(t, 0.3)]
    )


def _leaders(model, config, track):
    stream = DecisionMaker(model, config, track.joint_names, rejection=None)
    led = []
    for time, frame in zip(track.times, track.positions, strict=True):
        if stream.push(float(time), frame) is not None and stream.last_observation.best:
            led.append(model.classes[stream.last_observation.best.leader])
    return led


def test_enrolled_takes_change_the_reading_for_that_model_only(model, fitted):
    config = fitted[1]
    track, t0 = _person_with(_zigzag)
    before = _leaders(model, config, track)
    assert "circle" not in before  # a zigzag reads as strokes, never as the circle
    examples = enrol(model, config, track, [Take("circle", t0 + 3.5, t0 + 8.5)], per_take=6)
    assert examples.behaviours == ("circle",) * 6
    assert examples.readings.shape == (6, config.length, 3)
    mine = with_examples(model, examples)
    assert len(mine.training_codes) == len(model.training_codes) + 6
    again, _ = _person_with(_zigzag, seed=22)  # another take of the same motion
    after = _leaders(mine, config, again)
    assert after.count("circle") >= 0.1 * len(after)  # six examples among 300 flights
    assert "circle" not in _leaders(model, config, again)  # the library itself is unchanged


def test_a_take_with_the_hand_at_rest_is_refused_with_the_reason(model, fitted):
    track, t0 = _person_with(lambda t: np.repeat(REST[None], len(t), 0))
    with pytest.raises(EnrolmentError, match=r"hover take at 3.0-8.0 s .*\(arms at rest\)"):
        enrol(model, fitted[1], track, [Take("hover", t0 + 3.0, t0 + 8.0)])


def test_unknown_behaviours_and_bad_examples_are_refused(model, fitted):
    track, t0 = _person_with(_zigzag)
    with pytest.raises(EnrolmentError, match="no behaviour wave"):
        enrol(model, fitted[1], track, [Take("wave", t0 + 3.0, t0 + 8.0)])
    with pytest.raises(ValueError, match="end after"):
        Take("hover", 2.0, 2.0)
    with pytest.raises(ValueError):
        Examples(np.zeros((2, 32, 3)), ("hover",))
    with pytest.raises(ValueError, match="samples"):
        with_examples(model, Examples(np.zeros((1, 10, 3)), ("hover",)))
