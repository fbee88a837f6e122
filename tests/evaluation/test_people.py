"""The people generator's ground truth is what the motion shows, it varies as documented, and
it is seeded.

Ground-truth checks use an ideal tracker (no noise, every joint, a frame every 10 ms, the
generator's own grid) so that they test the motion itself; the tracker model is checked on
its own. They use tuning seeds; the variety
checks read the test seeds' parameters only (no recogniser is involved).
"""

from __future__ import annotations

import itertools
from collections import Counter
from dataclasses import replace

import numpy as np
import pytest

from evaluation.census import describe
from evaluation.everyday import ACT_WEIGHTS, REST, WALK
from evaluation.motion import DT
from evaluation.people import everyday_session, mime_session
from evaluation.splits import Part, seeds
from evaluation.strokes import PLANES, SUMMON_ENDS
from evaluation.tracking import IDEAL_TRACKER, JOINT_SETS, THESIS_JOINTS
from recogniser.types import BEHAVIOURS

GROUND_TRUTH_SEEDS = range(0, 24)


EVERY_SAMPLE = replace(IDEAL_TRACKER, rate=1.0 / DT)


@pytest.fixture(scope="module")
def ideal_sessions():
    return [mime_session(seed, tracker=EVERY_SAMPLE) for seed in GROUND_TRUTH_SEEDS]


@pytest.fixture(scope="module")
def test_sessions():
    return [mime_session(seed) for seed in seeds(Part.TEST, 40)]


def stroke(session, mime, joint=None, pad=0.0):
    """The joint (default the miming hand) relative to the torso over the stroke."""
    track = session.track
    inside = (track.times >= mime.start - pad) & (track.times <= mime.end + pad)
    return track.joint(joint or mime.hand)[inside] - track.joint("torso")[inside], inside


def mimes_of(sessions, behaviour):
    return [(s, m) for s in sessions for m in s.mimes if m.behaviour == behaviour]


def test_a_circle_turns_as_often_as_stated_in_the_stated_plane(ideal_sessions):
    circles = mimes_of(ideal_sessions, "circle")
    assert len(circles) == len(GROUND_TRUTH_SEEDS)
    assert {m.detail["plane"] for _, m in circles} >= {"flat", "frontal", "tilted"}
    for session, mime in circles:
        hand, _ = stroke(session, mime)
        normal = np.asarray(mime.detail["normal"])
        first = np.cross(normal, [0.3, 0.5, 0.7])
        first /= np.linalg.norm(first)
        second = np.cross(normal, first)
        # The unwrapped angle about the stated centre (hand and centre relative to the torso).
        around = hand - np.asarray(mime.detail["centre"])
        angle = np.unwrap(np.arctan2(around @ second, around @ first))
        turns = (angle[-1] - angle[0]) / (2 * np.pi)

        # On an ellipse of aspect >= 0.75 the polar angle strays up to atan(0.25 / 2 sqrt(0.75))
        # = 0.021 turns from the drawn parameter, at each end: 0.043 at most.
        assert turns == pytest.approx(mime.detail["sense"] * mime.detail["turns"], abs=0.043)
        assert np.std(hand @ normal) < 0.1 * mime.detail["radius"] + 0.002  # in the plane
        assert 0.8 <= mime.detail["turns"] <= 2.2


def test_take_off_rises_and_land_sinks_by_the_stated_amplitude(ideal_sessions):
    for behaviour, sign in (("take_off", 1.0), ("land", -1.0)):
        for session, mime in mimes_of(ideal_sessions, behaviour):
            hand, _ = stroke(session, mime)
            rise = hand[-1, 1] - hand[0, 1]
            assert rise == pytest.approx(sign * mime.detail["amplitude"], abs=0.025)
            assert 0.1 <= mime.detail["amplitude"] <= 0.6
            assert 0.6 - 0.011 <= mime.end - mime.start <= 3.0


def test_a_summon_ends_in_front_of_beside_or_behind_the_torso_as_stated(ideal_sessions):
    ends = Counter()
    for session, mime in mimes_of(ideal_sessions, "summon"):
        hand, inside = stroke(session, mime)
        track = session.track
        left = track.joint("shoulder_left")[inside] - track.joint("shoulder_right")[inside]
        left[:, 1] = 0.0
        forward = np.cross(left[-1] / np.linalg.norm(left[-1]), [0.0, 1.0, 0.0])
        end_forward = hand[-1] @ forward
        assert end_forward == pytest.approx(mime.detail["end_forward"], abs=0.05)
        assert hand[0] @ forward > end_forward + 0.05  # it comes towards the body
        ends[mime.detail["end"]] += 1
        if mime.detail["end"] == "behind":
            assert end_forward < -0.03
    assert set(ends) == set(SUMMON_ENDS)


def test_a_hover_and_the_holds_around_strokes_are_still(ideal_sessions):
    for session, mime in mimes_of(ideal_sessions, "hover"):
        hand, _ = stroke(session, mime)
        assert np.ptp(hand, axis=0).max() <= mime.detail["drift"] + 0.01
        assert mime.end - mime.start >= 1.0 - 0.011  # the last sample is one step short
    held = 0
    for session in ideal_sessions:
        for mime in session.mimes:
            times = session.track.times
            for before, seconds in (
                (True, mime.detail["hold_before"]),
                (False, mime.detail["hold_after"]),
            ):
                if seconds < 0.2:
                    continue
                if before:
                    inside = (times >= mime.start - seconds + 0.02) & (times <= mime.start)
                else:
                    inside = (times >= mime.end) & (times <= mime.end + seconds - 0.02)
                hand = session.track.joint(mime.hand)[inside] - session.track.joint("torso")[inside]
                assert np.ptp(hand, axis=0).max() < 0.015
                held += 1
    assert held > 20


def test_a_left_handed_mime_moves_the_left_hand(ideal_sessions):
    lefties = [s for s in ideal_sessions if s.person.side == "left"]
    assert lefties, "the ground-truth seeds hold no left-handed person"
    for session in ideal_sessions:
        miming = f"hand_{session.person.side}"
        other = "hand_right" if miming == "hand_left" else "hand_left"
        for mime in session.mimes:
            assert mime.hand == miming
            if mime.behaviour == "hover":
                continue
            own, _ = stroke(session, mime)
            idle, _ = stroke(session, mime, other)
            assert np.ptp(own, axis=0).max() > 3 * np.ptp(idle, axis=0).max()


def test_ground_truth_covers_the_session_in_order():
    for seed in range(5):
        session = mime_session(seed)
        pieces = sorted(
            [(s.start, s.end) for s in session.non_mimes]
            + [(m.episode_start, m.episode_end) for m in session.mimes]
        )
        assert pieces[0][0] == 0.0
        for (_, end), (start, _) in itertools.pairwise(pieces):
            assert start == pytest.approx(end, abs=1e-9)  # no gap, no overlap
        assert pieces[-1][1] >= session.track.times[-1] - 0.1
        assert sorted(m.behaviour for m in session.mimes) == sorted(BEHAVIOURS)


def test_everyday_sessions_hold_only_labelled_non_mime_motion():
    labels = Counter()
    for seed in range(4):
        session = everyday_session(seed, seconds=45.0)
        assert session.mimes == ()
        assert session.track.duration >= 44.0
        spans = session.non_mimes
        assert spans[0].start == 0.0
        assert all(a.end == pytest.approx(b.start) for a, b in itertools.pairwise(spans))
        labels.update(s.label for s in spans)
    assert set(labels) <= {*ACT_WEIGHTS, REST, WALK}
    assert len(set(labels) - {REST, WALK}) >= 6


def test_seeds_reproduce_and_differ():
    first, again = mime_session(10_003), mime_session(10_003)
    assert first.track.equals(again.track)
    assert first.mimes == again.mimes
    assert not np.array_equal(first.track.times[:50], mime_session(10_004).track.times[:50])
    everyday = everyday_session(10_003)
    assert everyday.person != first.person  # a different kind of session draws anew


def test_the_drawn_trackers_lose_and_corrupt_joints_without_exploding(test_sessions):
    for session in test_sessions:
        track, tracker = session.track, session.tracker
        finite = np.isfinite(track.positions)
        assert (finite | np.isnan(track.positions)).all()
        assert np.abs(track.positions[finite]).max() < 8.0
        assert 14.0 < track.frame_rate < 31.0
        if tracker.joint_set == "thesis":
            assert track.joint_names == THESIS_JOINTS and not track.has_joint("torso")
        elif tracker.joint_set == "torso unsent":
            assert np.isnan(track.joint("torso")).all()
        elif tracker.joint_set == "neck unsent":
            assert np.isnan(track.joint("neck")).all()
        hand = track.joint(f"hand_{session.person.side}")
        assert np.isfinite(hand).all(axis=1).mean() > 0.8
        # Noise of 1-3 cm: a resting torso is never perfectly still.
        if track.has_joint("torso") and tracker.joint_set != "torso unsent":
            assert np.nanstd(np.diff(track.joint("torso")[:, 0])) > 0.005


def test_the_test_seeds_span_the_documented_variety(test_sessions):
    people = [s.person for s in test_sessions]
    trackers = [s.tracker for s in test_sessions]
    mimes = [m for s in test_sessions for m in s.mimes]
    assert 0.1 <= np.mean([p.side == "left" for p in people]) <= 0.45
    heights = [p.body.height for p in people]
    assert min(heights) < 1.5 and max(heights) > 1.8
    assert min(t.rate for t in trackers) < 18 and max(t.rate for t in trackers) > 27
    assert {t.joint_set for t in trackers} == set(JOINT_SETS)
    assert all(0.01 <= t.noise <= 0.03 for t in trackers)
    assert {m.detail["plane"] for m in mimes if m.behaviour == "circle"} == set(PLANES)
    summons = [m.detail for m in mimes if m.behaviour == "summon"]
    assert {d["end"] for d in summons} == set(SUMMON_ENDS)
    assert {d["style"] for d in summons} == {"pull", "beckon"}
    durations = [m.end - m.start for m in mimes]
    assert min(durations) < 0.9 and max(durations) > 2.7
    assert sum(m.detail["hold_before"] == 0 for m in mimes) > 0.2 * len(mimes)
    assert len(mimes) == 200


def test_the_census_reports_what_the_sessions_hold():
    sessions = [mime_session(seed) for seed in range(3)]
    text = describe(sessions)
    assert "3 sessions" in text and "15 mimes" in text
    assert f"left-handed {sum(s.person.side == 'left' for s in sessions)}" in text
