"""Flight-mimes: a person tracing the robot's flights keeps each flight's meaning (a climb
rises, a summon comes towards the body, a circle stays a planar figure), at the drawn size,
by the stated hand, and is seeded. Checked on the motion itself with an ideal tracker."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from evaluation.body import Body
from evaluation.flight_mimes import flight_session, flight_shapes, flight_stroke
from evaluation.motion import DT
from evaluation.tracking import IDEAL_TRACKER
from recogniser.flight_shape import FlightShape, shape_of
from recogniser.synthetic_flights import synthetic_behaviours
from recogniser.types import BEHAVIOURS, CIRCLE, LAND, SUMMON, TAKE_OFF

EVERY_SAMPLE = replace(IDEAL_TRACKER, rate=1.0 / DT)


@pytest.fixture(scope="module")
def library():
    return synthetic_behaviours(20, random_state=1)


@pytest.fixture(scope="module")
def sessions(library):
    return [flight_session(seed, library, tracker=EVERY_SAMPLE) for seed in range(16)]


def _stroke(session, mime, joint=None):
    """The joint (default the miming hand) over the stroke, relative to the torso, in the
    body frame (x the person's left, y up, z forward)."""
    track = session.track
    inside = (track.times >= mime.start) & (track.times <= mime.end)
    left = track.joint("shoulder_left")[inside] - track.joint("shoulder_right")[inside]
    left[:, 1] = 0.0
    left /= np.linalg.norm(left, axis=1, keepdims=True)
    up = np.array([0.0, 1.0, 0.0])
    forward = np.cross(left, up)
    relative = track.joint(joint or mime.hand)[inside] - track.joint("torso")[inside]
    return np.stack([(relative * axis).sum(axis=1) for axis in (left, up + 0 * left, forward)], 1)


def test_each_session_traces_one_flight_of_every_behaviour(sessions):
    for session in sessions:
        assert sorted(m.behaviour for m in session.mimes) == sorted(BEHAVIOURS)
        assert {m.hand for m in session.mimes} <= {"hand_left", "hand_right"}
    assert {m.hand for s in sessions for m in s.mimes} == {"hand_left", "hand_right"}


def test_a_single_stroke_keeps_its_flight_s_direction(sessions):
    checked = {TAKE_OFF: 0, LAND: 0, SUMMON: 0}
    for session in sessions:
        for mime in session.mimes:
            single = mime.detail["repeats"] == 1 and mime.detail["shape"] == FlightShape.STROKE
            if mime.behaviour not in checked or not single:
                continue
            hand = _stroke(session, mime)
            net = hand[-1] - hand[0]
            size = mime.detail["size"]
            if mime.behaviour == TAKE_OFF:
                assert net[1] > 0.4 * size
            elif mime.behaviour == LAND:
                assert net[1] < -0.4 * size
            else:  # towards the body: less far in front of it at the end
                assert net[2] < -0.4 * size
            checked[mime.behaviour] += 1
    assert min(checked.values()) >= 3


def test_the_stroke_is_the_drawn_size_and_a_circle_stays_a_planar_figure(sessions):
    circles, planar = 0, 0
    for session in sessions:
        for mime in session.mimes:
            hand = _stroke(session, mime)
            extent = float(np.ptp(hand, axis=0).max())
            # tremor (<= 4 mm) on top; the arm's reach may pull a far point in
            assert extent <= mime.detail["size"] + 0.02
            if mime.detail["shape"] != FlightShape.STILL:
                assert extent >= 0.6 * mime.detail["size"]
            if mime.behaviour == CIRCLE:
                circles += 1
                planar += shape_of(hand, 0.05) is FlightShape.PLANAR
    # a part of a circle (35 % of the flights are cut to 65-100 %) may be an arc
    assert circles == len(sessions) and planar >= 0.7 * circles


def test_the_other_hand_stays_put_during_a_stroke(sessions):
    for session in sessions:
        for mime in session.mimes:
            other = "hand_left" if mime.hand == "hand_right" else "hand_right"
            idle = _stroke(session, mime, other)
            assert float(np.ptp(idle, axis=0).max()) < 0.05


def test_planes_repeats_and_parts_vary(library):
    body = Body.of_height(1.75, np.random.default_rng(0))
    shapes = flight_shapes(library)
    rng = np.random.default_rng(1)
    circles = [f for f in library if f.label == CIRCLE]
    strokes = [f for f in library if f.label == SUMMON]
    planes = {
        flight_stroke(f, shapes[id(f)], body, "left", rng).detail["plane"] for f in circles * 3
    }
    assert planes >= {"flat", "frontal", "sideways"}
    repeats = {
        flight_stroke(f, shapes[id(f)], body, "left", rng).detail["repeats"] for f in strokes
    }
    assert repeats >= {1, 3}


def test_sessions_are_seeded(library):
    a, b = flight_session(3, library), flight_session(3, library)
    np.testing.assert_array_equal(a.track.positions, b.track.positions)
    assert a.mimes == b.mimes
    assert not np.array_equal(
        a.track.positions[:50], flight_session(4, library).track.positions[:50]
    )


def test_an_unlabelled_flight_is_refused(library):
    flight = library[0]
    unlabelled = type(flight)(flight.times, flight.positions, flight.joint_names)
    body = Body.of_height(1.7, np.random.default_rng(0))
    with pytest.raises(ValueError, match="labelled"):
        flight_stroke(unlabelled, FlightShape.STROKE, body, "right", np.random.default_rng(0))
