"""The independent generator's ground truth, read against the motion it generates.

Each check reads the exact motion (``Built.motion``: every joint at the script's 200
samples/s, before any tracker) and compares it with what the truth says: the stroke's
rise, sink, pull, stillness, turns and plane, the hand that mimes, and the spans that tile
the session.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from evaluation.independent import (
    Session,
    everyday_session,
    mime_session,
    shapes_session,
    traced_session,
)
from evaluation.independent.airshapes import SHAPES, draw_shape
from evaluation.independent.compose import Built, build_mimes, build_shapes, build_traces
from evaluation.independent.everyday import ACTS
from evaluation.independent.mimes import BEHAVIOURS, circle
from evaluation.independent.paths import by_arclength, is_closed_circle, winding
from evaluation.independent.person import RIGHT, draw_person
from evaluation.independent.sensor import JOINT_SETS
from recogniser.joints import JOINTS
from recogniser.track import JointTrack

MIME_SEEDS = range(8)


@pytest.fixture(scope="module")
def mimes() -> list[Built]:
    return [build_mimes(seed) for seed in MIME_SEEDS]


@pytest.fixture(scope="module")
def shapes() -> list[Built]:
    return [build_shapes(seed) for seed in range(4)]


def _flight(label: str, positions: np.ndarray, seconds: float) -> JointTrack:
    times = np.linspace(0.0, seconds, len(positions))
    return JointTrack(
        times, positions[:, None, :], ("vehicle",), label=label, source=f"test:{label}"
    )


def _flights() -> list[JointTrack]:
    """Hand-made vehicle flights, canonical frame, the user at the origin looking along -z."""
    s = np.linspace(0.0, 1.0, 120)
    ease = s**2 * (3 - 2 * s)
    ahead = np.array([0.5, 0.0, -4.0])
    angle = 2 * np.pi * ease
    return [
        _flight("take_off", ahead + np.outer(ease, [0.0, 2.5, 0.0]), 5.0),
        _flight("land", ahead + np.outer(1 - ease, [0.0, 2.5, 0.0]) + [0.0, 0.3, 0.0], 5.0),
        _flight(
            "hover",
            ahead + [0.0, 1.5, 0.0] + 0.03 * np.stack([np.sin(5 * s), np.cos(3 * s), s], -1),
            4.0,
        ),
        _flight("summon", np.array([1.0, 1.5, -6.0]) + np.outer(ease, [-0.7, 0.0, 4.0]), 5.0),
        _flight(
            "circle",
            np.stack([2 * np.cos(angle), np.full_like(s, 2.0), -5 + 2 * np.sin(angle)], -1),
            8.0,
        ),
    ]


@pytest.fixture(scope="module")
def traces() -> list[Built]:
    return [build_traces(seed, _flights()) for seed in range(3)]


# -- helpers ----------------------------------------------------------------------------


def at(track: JointTrack, joint: str, t: float) -> np.ndarray:
    """A joint at time ``t``, linearly interpolated between frames."""
    xyz = track.joint(joint)
    return np.array([np.interp(t, track.times, xyz[:, i]) for i in range(3)])


def during(track: JointTrack, joint: str, start: float, end: float) -> np.ndarray:
    """A joint from ``start`` to ``end``: the frames inside plus both ends interpolated."""
    inside = (track.times > start) & (track.times < end)
    return np.vstack([at(track, joint, start), track.joint(joint)[inside], at(track, joint, end)])


def path_length(points: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))


def mimes_of(builds: list[Built], behaviour: str):
    return [(b, m) for b in builds for m in b.session.mimes if m.behaviour == behaviour]


# -- the sessions as tracks ---------------------------------------------------------------


def _all_sessions(mimes, shapes, traces) -> list[Session]:
    return [b.session for b in (*mimes, *shapes, *traces)] + [everyday_session(1, 30.0)]


def test_sessions_are_valid_tracks_in_their_joint_set(mimes, shapes, traces):
    sets = set()
    for session in _all_sessions(mimes, shapes, traces):
        track = session.track
        assert np.all(np.diff(track.times) > 0)
        assert not np.isinf(track.positions).any()
        nan = np.isnan(track.positions)
        assert np.array_equal(nan.any(axis=2), nan.all(axis=2)), "NaN only as whole points"
        assert set(track.joint_names) <= set(JOINTS)
        sent = JOINT_SETS[session.joint_set]
        for joint in track.joint_names:
            if joint not in sent:
                assert np.isnan(track.joint(joint)).all(), f"{joint} is not in {session.joint_set}"
        assert set(sent) <= set(track.joint_names)
        assert track.subject.startswith("independent:")
        sets.add(session.joint_set)
    assert len(sets) >= 2, "joint sets should vary between sessions"


def test_the_tracker_adds_noise_and_loses_frames(mimes):
    for built in mimes:
        track, ideal = built.session.track, built.ideal
        shared = [JOINTS.index(j) for j in track.joint_names]
        seen = track.positions.reshape(-1, 3)
        exact = ideal.positions[:, shared].reshape(-1, 3)
        tracked = ~np.isnan(seen[:, 0])
        seen, exact = seen[tracked], exact[tracked]
        scale = float(np.sum(seen * exact) / np.sum(exact * exact))  # one camera's depth ambiguity
        assert abs(scale - 1.0) <= 0.1
        rms = float(np.sqrt(np.mean((seen - scale * exact) ** 2)))
        assert 0.002 < rms < 0.08, f"tracker error {rms:.4f} m"
        # the frames are the motion's, on the same clock as the truth
        for joint in ("hand_left", "torso"):
            expected = np.stack(
                [
                    np.interp(ideal.times, built.motion.times, built.motion.joint(joint)[:, i])
                    for i in range(3)
                ],
                -1,
            )
            assert np.abs(expected - ideal.joint(joint)).max() < 1e-3
    lost = [np.isnan(b.session.track.positions).any() for b in mimes]
    assert any(lost), "some sessions lose joints (occlusion, the view, the person)"


def test_same_seed_same_session_byte_for_byte():
    a, b = mime_session(11), mime_session(11)
    assert a.track.equals(b.track)
    assert a.track.positions.tobytes() == b.track.positions.tobytes()
    assert a.mimes == b.mimes and a.non_mimes == b.non_mimes and a.joint_set == b.joint_set
    c = mime_session(12)
    assert not np.array_equal(a.track.positions[:50], c.track.positions[:50], equal_nan=True)
    assert shapes_session(5).track.equals(shapes_session(5).track)
    assert everyday_session(5, 20.0).track.equals(everyday_session(5, 20.0).track)
    assert traced_session(5, _flights()).track.equals(traced_session(5, _flights()).track)


def test_spans_and_episodes_tile_the_session(mimes, shapes, traces):
    for session in _all_sessions(mimes, shapes, traces):
        pieces = sorted(
            [(m.episode_start, m.episode_end) for m in session.mimes]
            + [(s.start, s.end) for s in session.non_mimes]
        )
        assert pieces[0][0] <= session.track.times[0]
        assert pieces[-1][1] >= session.track.times[-1]
        for (_, end), (start, _) in itertools.pairwise(pieces):
            assert start == pytest.approx(end, abs=1e-9), "a gap or an overlap"
        assert all(e > s for s, e in pieces)


def test_each_behaviour_is_mimed_once(mimes):
    for built in mimes:
        assert sorted(m.behaviour for m in built.session.mimes) == sorted(BEHAVIOURS)
        assert 38.0 < built.session.track.duration < 70.0
    two = mime_session(3, ("circle", "land"))
    assert sorted(m.behaviour for m in two.mimes) == ["circle", "land"]
    with pytest.raises(ValueError, match="unknown behaviour"):
        mime_session(3, ("wave",))


def test_strokes_last_half_a_second_to_three(mimes):
    for built in mimes:
        for m in built.session.mimes:
            assert 0.45 <= m.end - m.start <= 3.3, (m.behaviour, m.end - m.start)
            if m.behaviour == "hover":
                assert 0.8 <= m.end - m.start <= 3.0


# -- each behaviour against its truth -----------------------------------------------------


@pytest.mark.parametrize(
    ("behaviour", "amount", "sign"), [("take_off", "rise_m", 1), ("land", "sink_m", -1)]
)
def test_take_offs_rise_and_lands_sink_by_their_detail(mimes, behaviour, amount, sign):
    for built, m in mimes_of(mimes, behaviour):
        up = np.array(m.detail["up_camera"])
        trunk = at(built.motion, "neck", m.start) - at(built.motion, "torso", m.start)
        assert np.degrees(np.arccos(up @ trunk / np.linalg.norm(trunk))) < 12, (
            "up is not the body's up"
        )
        assert up[1] > 0.9, "canonical y must be (nearly) up"
        move = at(built.motion, m.hand, m.end) - at(built.motion, m.hand, m.start)
        vertical = float(move @ up)
        assert sign * vertical == pytest.approx(m.detail[amount], abs=0.015)
        assert np.linalg.norm(move - vertical * up) < 0.4 * m.detail[amount] + 0.01


def test_summons_end_nearer_the_body_than_they_start(mimes):
    found = 0
    for built, m in mimes_of(mimes, "summon"):
        forward = np.array(m.detail["forward_camera"])
        assert forward[2] > 0.8, "a person facing the camera has forward towards it (+z)"

        def ahead(t, built=built, m=m, forward=forward):
            return float((at(built.motion, m.hand, t) - at(built.motion, "torso", t)) @ forward)

        pulled = ahead(m.start) - ahead(m.end)
        assert pulled == pytest.approx(m.detail["pull_m"], abs=0.03)
        assert pulled > 0.05
        found += 1
    assert found == len(MIME_SEEDS)


def test_hovers_are_still_raised_and_in_front(mimes):
    for built, m in mimes_of(mimes, "hover"):
        hand = during(built.motion, m.hand, m.start, m.end)
        assert np.ptp(hand, axis=0).max() < 0.05, "a hover is held still"
        torso = at(built.motion, "torso", (m.start + m.end) / 2)
        middle = at(built.motion, m.hand, (m.start + m.end) / 2) - torso
        assert middle @ np.array(m.detail["up_camera"]) > -0.08
        assert middle @ np.array(m.detail["forward_camera"]) > 0.12
        other = "hand_left" if m.hand == "hand_right" else "hand_right"
        below = at(built.motion, other, (m.start + m.end) / 2) - torso
        assert (middle - below) @ np.array(m.detail["up_camera"]) > 0.05, "the other arm rests"
        prep = during(built.motion, m.hand, m.start - 0.3, m.start)
        assert path_length(prep) > 0.02, "the hand arrives just before the hold starts"


def test_circles_turn_about_their_centre_in_their_plane(mimes):
    planes = set()
    for built, m in mimes_of(mimes, "circle"):
        hand = during(built.motion, m.hand, m.start, m.end)
        centre, normal = np.array(m.detail["centre_camera"]), np.array(m.detail["normal_camera"])
        turns = winding(hand, centre, normal)
        assert turns == pytest.approx(m.detail["direction"] * m.detail["turns"], abs=0.1)
        off_plane = (hand - centre) @ normal
        radius = m.detail["radius_m"]
        assert np.sqrt(np.mean(off_plane**2)) < 0.2 * radius + 0.015
        in_plane = np.linalg.norm((hand - centre) - np.outer(off_plane, normal), axis=1)
        assert np.median(in_plane) == pytest.approx(radius, rel=0.25, abs=0.015)
        planes.add(m.detail["plane"])
    assert len(planes) >= 2


@pytest.mark.parametrize("plane", ["facing", "flat", "sideways", "tilted"])
def test_circle_strokes_wind_in_every_plane(plane):
    """The stroke itself, in the body frame, for each plane (not left to the draw of seeds)."""
    rng = np.random.default_rng(7)
    seen = 0
    for _ in range(200):
        person = draw_person(rng)
        stroke = circle(rng, person, RIGHT, 1.0)
        if stroke.detail["plane"] != plane:
            continue
        points = stroke.points(400)
        normal = stroke.axes_body["normal"]
        turns = winding(points, stroke.points_body["centre"], normal)
        assert turns == pytest.approx(stroke.detail["direction"] * stroke.detail["turns"], abs=0.05)
        assert np.abs((points - stroke.points_body["centre"]) @ normal).max() < 0.031
        seen += 1
    assert seen >= 5


def test_the_stated_hand_does_the_mime(mimes):
    for built, m in (
        pair for b in ("take_off", "land", "summon", "circle") for pair in mimes_of(mimes, b)
    ):
        other = "hand_left" if m.hand == "hand_right" else "hand_right"
        torso = during(built.motion, "torso", m.start, m.end)
        mover = np.ptp(during(built.motion, m.hand, m.start, m.end) - torso, axis=0).max()
        still = np.ptp(during(built.motion, other, m.start, m.end) - torso, axis=0).max()
        assert mover > 3 * still + 0.03, (m.behaviour, m.hand, mover, still)
    hands = {m.hand for b in mimes for m in b.session.mimes}
    assert hands == {"hand_left", "hand_right"}


def test_strokes_start_and_end_where_the_motion_does(mimes):
    for built, m in (
        pair for b in ("take_off", "land", "summon", "circle") for pair in mimes_of(mimes, b)
    ):
        ideal = built.motion
        period = 0.03

        def speed(t, ideal=ideal, m=m, period=period):
            """The hand's speed about the torso (the body sways), over two frames."""
            a = at(ideal, m.hand, t - period) - at(ideal, "torso", t - period)
            b = at(ideal, m.hand, t + period) - at(ideal, "torso", t + period)
            return float(np.linalg.norm(b - a) / (2 * period))

        inside = np.linspace(m.start, m.end, 60)
        peak = max(speed(t) for t in inside)
        # the hand is at rest where the stroke starts and ends, but for a person's tremor
        assert speed(m.start) < 0.45 * peak + 0.02, m.behaviour
        assert speed(m.end) < 0.45 * peak + 0.02, m.behaviour
        assert peak > 0.05, "the stroke moves"
        # and it is where the drawn stroke begins and ends (sway moves the body a little)
        for name, t in (("start", m.start), ("end", m.end)):
            if f"{name}_camera" in m.detail:
                gap = np.linalg.norm(at(ideal, m.hand, t) - np.array(m.detail[f"{name}_camera"]))
                assert gap < 0.04, (m.behaviour, name, gap)


# -- shapes, everyday motion, traces ------------------------------------------------------


def test_the_circle_detector_sees_the_circles(mimes):
    circles = [during(b.motion, m.hand, m.start, m.end) for b, m in mimes_of(mimes, "circle")]
    assert all(is_closed_circle(points) for points in circles)


def test_shapes_are_not_closed_circles(shapes):
    drawn = 0
    for built in shapes:
        assert built.session.mimes == ()
        labels = {s.label for s in built.session.non_mimes}
        for act in built.acts:
            if act.stroke_start is None:
                continue
            assert act.label in SHAPES and act.label in labels
            points = during(built.motion, act.hand, act.stroke_start, act.stroke_end)
            assert not is_closed_circle(points), act.label
            assert path_length(points) > 0.15
            drawn += 1
    assert drawn >= 24


@pytest.mark.parametrize("name", SHAPES)
def test_every_shape_stroke_is_not_a_circle(name):
    rng = np.random.default_rng(3)
    for _ in range(5):
        stroke = draw_shape(rng, draw_person(rng), RIGHT, name)
        points = stroke.points(600)
        assert not is_closed_circle(points)
        extent = np.ptp(points, axis=0).max()
        assert 0.06 < extent < 0.5


def test_everyday_sessions_have_no_mime():
    for seed in range(3):
        session = everyday_session(seed, 40.0)
        assert session.mimes == ()
        assert session.track.duration == pytest.approx(40.0, abs=0.5)
        assert {s.label for s in session.non_mimes} <= set(ACTS) | {"idle", "walk_in"}
    short = [everyday_session(seed, 2.0) for seed in range(8)]
    assert any(s.non_mimes[0].label == "walk_in" for s in short), "some open by walking in"
    for session in short:
        assert session.track.duration == pytest.approx(2.0, abs=0.2)
        assert session.non_mimes[-1].end == pytest.approx(session.non_mimes[0].start + 2.0)
    with pytest.raises(ValueError):
        everyday_session(0, 0.0)


def _flight_in_camera(flight: JointTrack, detail) -> np.ndarray:
    body = flight.joint("vehicle") @ np.array(detail["flight_to_body"]).T
    axes = np.array([detail["left_camera"], detail["up_camera"], detail["forward_camera"]])
    return body @ axes


def test_traced_flights_keep_their_shape_and_direction(traces):
    for built in traces:
        flights = {f.label: f for f in _flights()}
        assert [m.behaviour for m in built.session.mimes] == list(flights)
        for m in built.session.mimes:
            hand = during(built.motion, m.hand, m.start, m.end)
            if m.behaviour == "hover":
                assert np.ptp(hand, axis=0).max() < 0.05
                continue
            expected = by_arclength(_flight_in_camera(flights[m.behaviour], m.detail))
            traced = by_arclength(hand)
            a, b = (expected - expected.mean(0)).ravel(), (traced - traced.mean(0)).ravel()
            assert np.corrcoef(a, b)[0, 1] > 0.95, m.behaviour
            assert 0.1 < m.detail["extent_m"] < 0.45
            up, forward = np.array(m.detail["up_camera"]), np.array(m.detail["forward_camera"])
            move = hand[-1] - hand[0]
            if m.behaviour == "take_off":
                assert move @ up > 0.08
            if m.behaviour == "land":
                assert move @ up < -0.08
            if m.behaviour == "summon":
                torso = [at(built.motion, "torso", t) for t in (m.start, m.end)]
                assert (hand[-1] - torso[1]) @ forward < (hand[0] - torso[0]) @ forward - 0.08


def test_traced_sessions_take_their_labels_from_behaviour_of():
    flights = [f.relabelled(None) for f in _flights()[:2]]
    with pytest.raises(ValueError, match="behaviour_of"):
        traced_session(0, flights)
    session = traced_session(0, flights, behaviour_of=lambda f: "hover")
    assert [m.behaviour for m in session.mimes] == ["hover", "hover"]


def test_bones_keep_their_length(mimes):
    """The arm model never stretches a bone (every hand target was within reach)."""
    for built in mimes[:4]:
        ideal = built.motion
        for side in ("left", "right"):
            for a, b in (
                (f"shoulder_{side}", f"elbow_{side}"),
                (f"elbow_{side}", f"wrist_{side}"),
                (f"wrist_{side}", f"hand_{side}"),
            ):
                length = np.linalg.norm(ideal.joint(a) - ideal.joint(b), axis=1)
                assert np.ptp(length) < 0.002, (a, b)
        left, right = ideal.joint("shoulder_left"), ideal.joint("shoulder_right")
        facing = np.abs(np.array(built.session.mimes[0].detail["forward_camera"])[0]) < 0.55
        if facing:
            assert np.mean(left[:, 0] > right[:, 0]) > 0.9, (
                "the subject's left is the camera's right"
            )
