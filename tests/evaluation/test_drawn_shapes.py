"""Shapes drawn in the air: never a circle, every one a labelled non-mime span, seeded."""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest

from evaluation.body import Body
from evaluation.drawn_shapes import SHAPES, drawn_shape, outline, shapes_session
from evaluation.motion import DT
from evaluation.tracking import IDEAL_TRACKER
from recogniser.normalise import level_plane, winding
from recogniser.window_features import corner_share


@pytest.mark.parametrize("name", SHAPES)
def test_no_shape_is_a_circle(name):
    """A circle turns evenly about its centre at an even distance: none of these does both."""
    body = Body.of_height(1.75, np.random.default_rng(0))
    rng = np.random.default_rng(1)
    for _ in range(5):
        path = drawn_shape(name, body, "right", rng).path
        level, _ = level_plane(path)
        radius = np.hypot(*(level - 0.5 * (level.max(0) + level.min(0)))[:, [0, 2]].T)
        even_radius = radius.std() / radius.mean() < 0.12
        one_turn = abs(winding(level)[-1] - winding(level)[0]) / (2 * np.pi) > 0.8
        assert not (even_radius and one_turn and corner_share(path[::5]) < 0.4), name


def test_outlines_with_corners_turn_at_their_corners():
    for name in ("tick", "triangle", "square"):
        points, corners = outline(name, np.random.default_rng(0))
        assert corners and len(points) >= 3


def test_a_session_labels_every_shape_and_holds_no_mime():
    session = shapes_session(2, tracker=replace(IDEAL_TRACKER, rate=1.0 / DT))
    assert session.mimes == ()
    labels = [span.label for span in session.non_mimes]
    assert sum(label in SHAPES for label in labels) == 6
    spans = sorted(session.non_mimes, key=lambda s: s.start)
    for before, after in itertools.pairwise(spans):
        assert after.start == pytest.approx(before.end, abs=1e-9)  # no gaps, no overlaps
    assert spans[0].start == 0.0
    assert spans[-1].end == pytest.approx(session.track.times[-1], abs=0.05)


def test_shapes_are_seeded():
    a, b = shapes_session(5), shapes_session(5)
    np.testing.assert_array_equal(a.track.positions, b.track.positions)
    assert a.non_mimes == b.non_mimes
