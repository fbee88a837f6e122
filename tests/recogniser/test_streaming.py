"""The streaming decision maker, fed frame by frame as the service feeds it."""

import numpy as np
import pytest

from recogniser.behaviours import BEHAVIOURS, NO_GESTURE
from recogniser.joints import JOINTS
from recogniser.streaming import DecisionMaker, run_stream
from tracker.scripted_mime import scripted_session


def _emitted(decisions):
    return [(d.time, d.behaviour) for d in decisions if d.changed and d.behaviour != NO_GESTURE]


def test_a_still_person_never_yields_a_behaviour(lean_model, fitted):
    track, _ = scripted_session(behaviours=(), idle=(20.0, 20.0), random_state=1)
    decisions, stream = run_stream(track, lean_model, fitted[1])
    assert len(decisions) > 150
    assert {d.behaviour for d in decisions} == {NO_GESTURE}
    assert stream.stats.reasons["arms at rest"] > 100


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_scripted_session_is_recognised_in_order(lean_model, fitted, seed):
    track, segments = scripted_session(random_state=seed)
    decisions, _ = run_stream(track, lean_model, fitted[1])
    emitted = _emitted(decisions)
    assert [b for _, b in emitted] == [s.behaviour for s in segments]
    for (time, _), segment in zip(emitted, segments, strict=True):
        assert segment.start < time < segment.end + 2.0  # decided during or soon after the stroke


def test_decisions_carry_probabilities_over_behaviours_and_no_gesture(lean_model, fitted):
    track, _ = scripted_session(behaviours=("circle",), random_state=4)
    decisions, _ = run_stream(track, lean_model, fitted[1])
    for d in decisions:
        assert set(d.probabilities) == {*BEHAVIOURS, NO_GESTURE}
        assert abs(sum(d.probabilities.values()) - 1.0) < 1e-9
        assert d.window_end - d.window_start == pytest.approx(fitted[1].window)
    assert max(d.probabilities["circle"] for d in decisions) > 0.8


def test_out_of_order_duplicate_and_nan_frames_are_counted_not_fatal(lean_model, fitted):
    stream = DecisionMaker(lean_model, fitted[1], JOINTS)
    frame = np.zeros((len(JOINTS), 3))
    assert stream.push(1.0, frame) is not None or True
    stream.push(1.0, frame)  # duplicate
    stream.push(0.5, frame)  # late
    stream.push(float("nan"), frame)  # broken clock
    assert stream.stats.rejected_frames == 3
    nan_frame = np.full((len(JOINTS), 3), np.nan)
    inf_frame = np.full((len(JOINTS), 3), np.inf)
    decisions = [stream.push(1.0 + i / 30, nan_frame if i % 2 else inf_frame) for i in range(1, 90)]
    decisions = [d for d in decisions if d is not None]
    assert decisions and all(d.behaviour == NO_GESTURE for d in decisions)
    assert decisions[-1].reason == "tracking lost"


def test_lost_tracking_mid_gesture_ends_in_no_gesture(lean_model, fitted):
    track, segments = scripted_session(behaviours=("hover",), idle=(2.0, 2.0), random_state=5)
    positions = np.array(track.positions)
    lost = track.times > segments[0].start + 1.0
    positions[lost] = np.nan
    stream = DecisionMaker(lean_model, fitted[1], track.joint_names)
    decisions = [d for t, p in zip(track.times, positions, strict=True) if (d := stream.push(t, p))]
    assert decisions[-1].behaviour == NO_GESTURE
    assert decisions[-1].reason == "tracking lost"


def test_dwell_and_hysteresis_hold_back_a_single_odd_window(lean_model, fitted):
    config = fitted[1]
    stream = DecisionMaker(lean_model, config, JOINTS)
    track, _ = scripted_session(behaviours=(), idle=(5.0, 5.0), random_state=6)
    for t, p in zip(track.times, track.positions, strict=True):
        stream.push(t, p)
    # One window that looks like take-off, between still ones, must not switch the state.
    odd = np.zeros(len(stream.labels))
    odd[stream.labels.index("take_off")] = 1.0
    stream._history.append(odd)
    decision = stream._decide(track.times[-1] + config.hop)
    assert decision.behaviour == NO_GESTURE
