"""The field frame and the conversions the adapter makes (pure)."""

from __future__ import annotations

import math

import pytest

from service.drone import path_clearance
from service.frames import EARTH_RADIUS_M, FieldFrame, global_to_ned, ned_to_global

ZURICH = (47.3977434, 8.5455942, 489.4)  # PX4's SITL home


def test_a_metre_north_and_east_in_degrees():
    lat, lon, alt = ned_to_global(ZURICH, (1.0, 1.0, -2.0))
    assert lat - ZURICH[0] == pytest.approx(math.degrees(1 / EARTH_RADIUS_M))
    east_degree = math.degrees(1 / (EARTH_RADIUS_M * math.cos(math.radians(ZURICH[0]))))
    assert lon - ZURICH[1] == pytest.approx(east_degree)
    assert alt == pytest.approx(491.4)  # 2 m up


@pytest.mark.parametrize("ned", [(0, 0, 0), (8.0, -2.0, -3.0), (-150.0, 320.0, 12.5)])
def test_field_conversions_round_trip(ned):
    field = FieldFrame(ZURICH)
    assert field.to_ned(field.to_global(ned)) == pytest.approx(ned, abs=1e-6)


def test_the_same_point_in_two_frames_differs_by_their_origins():
    """Home moved 6 m north after a landing there: a point 8 m north of the field origin is
    2 m north of home. Converting with the wrong origin is the 6 m error PX4 showed."""
    field = FieldFrame(ZURICH)
    home = field.to_global((6.0, 0.0, 0.0))
    user = field.to_global((8.0, 0.0, 0.0))
    assert global_to_ned(home, user) == pytest.approx((2.0, 0.0, 0.0), abs=1e-6)
    wrong = ned_to_global(home, (8.0, 0.0, 0.0))  # "8 m north" taken from home
    assert field.to_ned(wrong) == pytest.approx((14.0, 0.0, 0.0), abs=1e-6)


def test_heights_are_kept_as_altitudes_not_offsets_of_another_frame():
    """A target at the drone's own down in the field frame is its own altitude: no climb."""
    field = FieldFrame(ZURICH)
    drone = (3.0, 1.0, -3.0)
    assert field.to_global(drone)[2] == pytest.approx(ZURICH[2] + 3.0)


@pytest.mark.parametrize("bad", [(91.0, 8.0, 400.0), (47.0, math.nan, 400.0), (47.0, 8.0)])
def test_a_bad_origin_is_refused(bad):
    with pytest.raises(ValueError, match="field origin"):
        FieldFrame(bad)  # type: ignore[arg-type]


def test_path_clearance_to_the_user():
    assert path_clearance((10, 0, 0), (2, 0, 0), (0, 0, 0)) == pytest.approx(2.0)  # short
    assert path_clearance((10, 0, 0), (-2, 0, 0), (0, 0.5, 0)) == pytest.approx(0.5)  # over
    assert path_clearance((3, 4, 0), (3, 4, 0), (0, 0, 0)) == pytest.approx(5.0)  # no move
