"""The streaming decision maker, fed frame by frame as the service feeds it."""

import numpy as np
import pytest

from recogniser.joints import JOINTS
from recogniser.streaming import DecisionMaker, run_stream
from recogniser.types import BEHAVIOURS, NO_GESTURE, Reason
from tracker.scripted_mime import scripted_session


def _emitted(decisions):
    return [(d.time, d.behaviour) for d in decisions if d.changed and d.behaviour != NO_GESTURE]


def test_a_still_person_never_yields_a_behaviour(model, fitted):
    track, _ = scripted_session(behaviours=(), idle=(20.0, 20.0), random_state=1)
    decisions, stream = run_stream(track, model, fitted[1])
    assert len(decisions) > 150
    assert {d.behaviour for d in decisions} == {NO_GESTURE}
    assert stream.stats.reasons[Reason.ARMS_AT_REST] > 100


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_a_scripted_session_is_recognised_in_order(model, fitted, seed):
    track, segments = scripted_session(random_state=seed)
    decisions, _ = run_stream(track, model, fitted[1])
    emitted = _emitted(decisions)
    assert [b for _, b in emitted] == [s.behaviour for s in segments]
    for (time, _), segment in zip(emitted, segments, strict=True):
        assert segment.start < time < segment.end + 2.0  # decided during or soon after the stroke


def test_decisions_carry_probabilities_over_behaviours_and_no_gesture(model, fitted):
    track, _ = scripted_session(behaviours=("circle",), random_state=4)
    decisions, _ = run_stream(track, model, fitted[1])
    for d in decisions:
        assert set(d.probabilities) == {*BEHAVIOURS, NO_GESTURE}
        assert abs(sum(d.probabilities.values()) - 1.0) < 1e-9
        # The window the decision's observation came from: one of the lengths classified.
        assert min(abs(d.window_end - d.window_start - w) for w in fitted[1].windows) < 1e-6
    assert max(d.probabilities["circle"] for d in decisions) > 0.8


def test_out_of_order_duplicate_and_nan_frames_are_counted_not_fatal(model, fitted):
    stream = DecisionMaker(model, fitted[1], JOINTS)
    frame = np.zeros((len(JOINTS), 3))
    first = stream.push(1.0, frame)  # the first frame is a window hop: it warms up
    assert first is not None and first.reason == Reason.WARMING_UP
    stream.push(1.0, frame)  # duplicate
    stream.push(0.5, frame)  # late
    stream.push(float("nan"), frame)  # broken clock
    assert stream.stats.rejected_frames == 3
    nan_frame = np.full((len(JOINTS), 3), np.nan)
    inf_frame = np.full((len(JOINTS), 3), np.inf)
    decisions = [stream.push(1.0 + i / 30, nan_frame if i % 2 else inf_frame) for i in range(1, 90)]
    decisions = [d for d in decisions if d is not None]
    assert decisions and all(d.behaviour == NO_GESTURE for d in decisions)
    assert decisions[-1].reason == Reason.TRACKING_LOST


def test_lost_tracking_mid_gesture_ends_in_no_gesture(model, fitted):
    track, segments = scripted_session(behaviours=("hover",), idle=(2.0, 2.0), random_state=5)
    positions = np.array(track.positions)
    lost = track.times > segments[0].start + 1.0
    positions[lost] = np.nan
    stream = DecisionMaker(model, fitted[1], track.joint_names)
    decisions = [d for t, p in zip(track.times, positions, strict=True) if (d := stream.push(t, p))]
    assert decisions[-1].behaviour == NO_GESTURE
    assert decisions[-1].reason == Reason.TRACKING_LOST


def _with_hand_path(track, joint, path):
    """The track with one hand moved to ``path`` (T, 3) relative to the torso."""
    positions = np.array(track.positions)
    torso = positions[:, JOINTS.index("torso")]
    positions[:, JOINTS.index(joint)] = torso + path
    return positions


def _decide_all(stream, times, positions):
    return [d for t, p in zip(times, positions, strict=True) if (d := stream.push(t, p))]


def test_aimless_raised_motion_is_not_a_command(model, fitted):
    # A raised hand wandering aimlessly in front of the chest (fidgeting, gesturing while
    # talking) for 20 s: random sinusoids of 0.4-1 Hz on every axis, one hand, not fast.
    track, _ = scripted_session(behaviours=(), idle=(20.0, 20.0), random_state=7)
    rng = np.random.default_rng(0)
    t = track.times[:, None]
    frequency = rng.uniform(0.4, 1.0, size=(3, 3))
    phase = rng.uniform(0, 2 * np.pi, size=(3, 3))
    wander = sum(0.05 * np.sin(2 * np.pi * frequency[i] * t + phase[i]) for i in range(3))
    path = np.array([-0.15, 0.25, 0.3]) + wander
    stream = DecisionMaker(model, fitted[1], track.joint_names)
    decisions = _decide_all(stream, track.times, _with_hand_path(track, "hand_right", path))
    # Nearly every window is rejected by the learnt rejection. Known limit
    # (docs/method-choices.md): loopy horizontal wandering can still pass for a circle.
    assert stream.stats.reasons[Reason.NOT_A_MIME] > 0.7 * stream.stats.windows
    assert {b for _, b in _emitted(decisions)} <= {"circle"}


def test_both_hands_raised_is_no_gesture(model, fitted):
    # A hover mime, but the other hand is raised with it (goggles, clapping): mimes are
    # one-handed. (The left hand raised alone and still would be a left-handed hover.)
    track, segments = scripted_session(behaviours=("hover",), random_state=3)
    t = track.times
    during = (t > segments[0].start - 0.6) & (t < segments[0].end + 0.6)
    rest = (
        track.positions[:, track.joint_names.index("hand_left")]
        - track.positions[:, track.joint_names.index("torso")]
    )
    path = np.where(during[:, None], [0.15, 0.25, 0.3], rest)
    positions = _with_hand_path(track, "hand_left", path)
    stream = DecisionMaker(model, fitted[1], track.joint_names)
    decisions = _decide_all(stream, track.times, positions)
    assert _emitted(decisions) == []
    assert stream.stats.reasons["both hands raised"] > 10


def test_a_hand_raised_at_the_side_or_behind_is_not_a_mime(model, fitted):
    track, _ = scripted_session(behaviours=(), idle=(6.0, 6.0), random_state=8)
    for still in ([-0.7, 0.25, 0.1], [-0.15, 0.25, -0.1]):  # arm out sideways; hand behind
        stream = DecisionMaker(model, fitted[1], track.joint_names)
        decisions = _decide_all(
            stream, track.times, _with_hand_path(track, "hand_right", np.array(still))
        )
        assert _emitted(decisions) == []
        assert stream.stats.reasons[Reason.NOT_A_MIME] > 10  # the learnt rejection's


@pytest.mark.xfail(
    strict=True,
    reason="issue 16 (blocked): a fast swipe is read as a summon with the interim rejection "
    "(docs/method-choices.md)",
)
def test_a_fast_swipe_is_not_a_mime(model, fitted):
    # A summon-like stroke done fast, back and forth: 0.6 m in 0.4 s (2.4 m/s at the
    # middle: under max_speed, which real fast circles reach, so the learnt rejection's).
    track, _ = scripted_session(behaviours=(), idle=(8.0, 8.0), random_state=9)
    t = track.times - track.times[0]
    forward = 0.35 + 0.3 * np.sin(2 * np.pi * t / 0.8)
    path = np.column_stack([np.full_like(t, -0.15), np.full_like(t, 0.25), forward])
    stream = DecisionMaker(model, fitted[1], track.joint_names)
    decisions = _decide_all(stream, track.times, _with_hand_path(track, "hand_right", path))
    assert _emitted(decisions) == []
    assert stream.stats.reasons[Reason.NOT_A_MIME] > 10


def test_a_brief_still_raised_hand_is_not_yet_hover(model, fitted):
    # The hand pauses raised for 0.5 s (less than the shortest window): no hover. (Held
    # 0.8 s it is one: test_a_mime_as_people_make_it_is_recognised.)
    config = fitted[1]
    assert 0.5 < min(config.windows)
    track, _ = scripted_session(behaviours=(), idle=(8.0, 8.0), random_state=10)
    t = track.times - track.times[0]
    raised = (t > 3.0) & (t < 3.5)
    path = np.where(raised[:, None], [-0.15, 0.25, 0.3], [-0.22, -0.28, 0.05])
    stream = DecisionMaker(model, config, track.joint_names)
    decisions = _decide_all(stream, track.times, _with_hand_path(track, "hand_right", path))
    assert _emitted(decisions) == []


@pytest.mark.xfail(
    strict=True,
    reason="issue 16 (blocked): 1 wrong command in 20 scripted sessions with the interim rejection "
    "(docs/method-choices.md)",
)
def test_twenty_scripted_sessions_are_recognised_without_wrong_commands(model, fitted):
    recognised = wrong = total = 0
    for seed in range(20):
        track, segments = scripted_session(random_state=seed)
        decisions, _ = run_stream(track, model, fitted[1])
        matched = set()
        total += len(segments)
        for time, behaviour in _emitted(decisions):
            hit = [
                i
                for i, s in enumerate(segments)
                if i not in matched and s.behaviour == behaviour and s.start < time < s.end + 2.0
            ]
            if hit:
                matched.add(hit[0])
            else:
                wrong += 1
        recognised += len(matched)
    assert recognised >= 95 * total // 100
    assert wrong == 0


def _without(track, joint):
    """The track as a tracker that never sends ``joint`` would give it: the joint left out."""
    keep = [n for n in track.joint_names if n != joint]
    positions = track.positions[:, [track.joint_names.index(n) for n in keep]]
    return type(track)(track.times, positions, tuple(keep))


def _unsent(track, joint):
    """The track as a hub that lists ``joint`` but never receives it gives it: NaN throughout."""
    positions = np.array(track.positions)
    positions[:, track.joint_names.index(joint)] = np.nan
    return type(track)(track.times, positions, track.joint_names)


@pytest.mark.parametrize(
    "variant",
    [
        pytest.param(
            lambda t: _without(_without(_without(t, "torso"), "wrist_left"), "wrist_right"),
            id="thesis tracker: no torso, no wrists",
        ),
        pytest.param(lambda t: _unsent(t, "torso"), id="torso listed, never sent"),
        pytest.param(lambda t: _unsent(t, "neck"), id="neck listed, never sent"),
    ],
)
def test_a_missing_torso_or_neck_falls_back_to_the_joints_that_are_there(model, fitted, variant):
    track, segments = scripted_session(random_state=2)
    decisions, stream = run_stream(variant(track), model, fitted[1])
    assert [b for _, b in _emitted(decisions)] == [s.behaviour for s in segments]
    # The person is tracked throughout: no window may say otherwise (the service would hover).
    assert stream.stats.reasons.get(Reason.TRACKING_LOST, 0) == 0


def test_a_pending_behaviour_is_not_decided_across_a_tracking_gap(model, fitted):
    track, _ = scripted_session(behaviours=("hover",), idle=(2.0, 2.0), random_state=5)
    stream = DecisionMaker(model, fitted[1], track.joint_names)
    for k, (t, frame) in enumerate(zip(track.times, track.positions, strict=True)):  # noqa: B007 (k: where tracking stops)
        decision = stream.push(float(t), frame)
        if decision is not None and decision.candidate == "hover":
            assert decision.behaviour == NO_GESTURE  # leading, but not yet held for its dwell
            break
    else:
        pytest.fail("hover never led the vote")
    # Tracking stops for 3 s; the hand is still raised when it comes back.
    after = [
        stream.push(float(t) + 3.0, f)
        for t, f in zip(track.times[k + 1 : k + 10], track.positions[k + 1 : k + 10], strict=True)
    ]
    decided = [d.behaviour for d in after if d is not None]
    assert decided and NO_GESTURE in decided and "hover" not in decided


def _mime(track, moves):
    """``track`` (a still person) with the right hand moved through ``moves``: a list of
    (seconds, path function of s in [0, 1] -> (n, 3) relative to the torso), one after the
    other from t = 2 s, the hand resting before and after."""
    positions = np.array(track.positions)
    torso = positions[:, JOINTS.index("torso")]
    rest = positions[0, JOINTS.index("hand_right")] - torso[0]
    t = track.times - track.times[0]
    path = np.repeat(rest[None], len(t), 0)
    start = 2.0
    for seconds, move in moves:
        inside = (t >= start) & (t < start + seconds)
        path[inside] = move((t[inside] - start) / seconds)
        start += seconds
    positions[:, JOINTS.index("hand_right")] = torso + path
    return positions, start


def _line(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return lambda s: a + (3 * s**2 - 2 * s**3)[:, None] * (b - a)


REST = np.array([-0.22, -0.28, 0.05])
CHEST = np.array([-0.15, 0.2, 0.3])


def _held(point, tremor=0.002):
    """A hand held at ``point`` with a few millimetres of tremor (8 Hz)."""
    point = np.asarray(point, float)
    return lambda s: point + tremor * np.sin(2 * np.pi * 8.0 * s)[:, None] * [1.0, 0.7, 0.4]


def _turn(centre, radius, turns=1.0):
    """``turns`` of a circle facing the camera about ``centre``, from its bottom."""
    centre = np.asarray(centre, float)
    return lambda s: (
        centre
        + radius
        * np.column_stack([np.sin(2 * np.pi * turns * s), -np.cos(2 * np.pi * turns * s), 0 * s])
    )


@pytest.mark.parametrize(
    ("expected", "moves"),
    [
        pytest.param(
            "take_off",
            [
                (0.5, _line(REST, [-0.15, -0.02, 0.3])),
                (0.8, _line([-0.15, -0.02, 0.3], [-0.15, 0.3, 0.3])),
                (0.5, _line([-0.15, 0.3, 0.3], REST)),
            ],
            id="a 0.8 s take-off with no holds, from torso height",
        ),
        pytest.param(
            "land",
            [
                (0.5, _line(REST, [-0.15, 0.3, 0.3])),
                (0.8, _line([-0.15, 0.3, 0.3], [-0.15, 0.0, 0.3])),
                (0.5, _line([-0.15, 0.0, 0.3], REST)),
            ],
            id="a 0.8 s land ending at torso height",
        ),
        pytest.param(
            "hover",
            [(0.5, _line(REST, CHEST)), (0.8, _held(CHEST)), (0.5, _line(CHEST, REST))],
            id="a hand held still for 0.8 s",
            marks=pytest.mark.xfail(
                strict=True, reason="issue 16 (blocked): a hover held 0.8 s is not commanded"
            ),
        ),
        pytest.param(
            "summon",
            [
                (0.5, _line(REST, [-0.15, 0.2, 0.5])),
                (0.8, _line([-0.15, 0.2, 0.5], [-0.15, 0.2, 0.25])),
                (0.5, _line([-0.15, 0.2, 0.25], REST)),
            ],
            id="a single 25 cm pull towards the body",
        ),
        pytest.param(
            "circle",
            [
                (0.5, _line(REST, CHEST - [0, 0.05, 0])),
                (1.0, _turn(CHEST, 0.05)),
                (0.5, _line(CHEST - [0, 0.05, 0], REST)),
            ],
            id="one turn of a 10 cm circle in 1 s",
            marks=pytest.mark.xfail(
                strict=True, reason="issue 16 (blocked): a 10 cm circle in 1 s is not commanded"
            ),
        ),
        pytest.param(
            "circle",
            [
                (0.6, _line(REST, [-0.15, 0.1, 0.3])),
                (
                    2.0,
                    lambda s: np.column_stack(
                        [
                            -0.15 + 0.15 * np.sin(4 * np.pi * s),
                            0.25 - 0.15 * np.cos(4 * np.pi * s),
                            np.full_like(s, 0.3),
                        ]
                    ),
                ),
                (0.6, _line([-0.15, 0.1, 0.3], REST)),
            ],
            id="two turns drawn upright",
        ),
        pytest.param(
            "summon",
            [
                (0.6, _line(REST, [-0.15, 0.2, 0.55])),
                (1.2, _line([-0.15, 0.2, 0.55], [-0.34, 0.2, -0.05])),
                (0.6, _line([-0.34, 0.2, -0.05], REST)),
            ],
            id="a summon ending beside the body",
            marks=pytest.mark.xfail(
                strict=True,
                reason="known limit (docs/method-choices.md): the learnt rejection scores this "
                "hand-made summon as not a mime",
            ),
        ),
    ],
)
def test_a_mime_as_people_make_it_is_recognised(model, fitted, expected, moves):
    track, _ = scripted_session(behaviours=(), idle=(8.0, 8.0), random_state=11)
    positions, end = _mime(track, moves)
    stream = DecisionMaker(model, fitted[1], track.joint_names)
    emitted = _emitted(_decide_all(stream, track.times, positions))
    assert [b for _, b in emitted] == [expected]
    assert 2.0 < emitted[0][0] < end + 1.0


def test_waving_hello_is_not_a_hover(model, fitted):
    """A hand waved beside the head at 2.5 Hz for 3 s: 8 cm side to side, a speed no gate
    on displacement over 0.2 s sees (0.2 s is half a period)."""
    track, _ = scripted_session(behaviours=(), idle=(8.0, 8.0), random_state=12)
    beside_head = np.array([-0.4, 0.55, 0.08])
    wave = lambda s: beside_head + np.outer(0.08 * np.sin(2 * np.pi * 7.5 * s), [1.0, 0, 0])  # noqa: E731
    positions, _ = _mime(
        track, [(0.6, _line(REST, beside_head)), (3.0, wave), (0.6, _line(beside_head, REST))]
    )
    stream = DecisionMaker(model, fitted[1], track.joint_names)
    assert _emitted(_decide_all(stream, track.times, positions)) == []
