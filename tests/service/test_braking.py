"""Where a braking multicopter comes to rest (service.braking, pure)."""

from __future__ import annotations

import math

import pytest

from service.braking import PX4_DEFAULTS, BrakingLimits, rest_distance, safe_speed, trajectory_stop

LIMITS = BrakingLimits(acceleration=3.0, jerk=4.0)  # PX4's MPC_ACC_HOR, MPC_JERK_AUTO


@pytest.mark.parametrize("speed", [1.0, 2.0, 3.0, 4.0])
def test_cruising_the_stop_is_the_braking_distance_plus_the_jerk_ramps(speed):
    # Fast enough to reach the limit: v^2/2A + v A/2j (the ramps in and out of -A).
    expected = speed**2 / 6 + speed * 3 / 8
    if speed * 4 >= 9:  # j v >= A^2: the limit is reached
        assert trajectory_stop(speed, 0.0, LIMITS) == pytest.approx(expected)
    else:  # too slow for the limit: shorter than the formula that assumes it
        assert trajectory_stop(speed, 0.0, LIMITS) < expected


def test_still_accelerating_it_needs_longer_and_already_braking_shorter():
    """Two seconds into a summon the vehicle was still accelerating: the issue-18 stop aimed
    on speed alone, 1.2-1.6 m ahead, and PX4 ran 4 m past the aim."""
    cruising = trajectory_stop(1.5, 0.0, LIMITS)
    assert trajectory_stop(1.5, 3.0, LIMITS) > cruising + 2.0
    assert trajectory_stop(1.5, -2.0, LIMITS) < cruising
    assert trajectory_stop(0.0, 0.0, LIMITS) == 0.0


def test_the_vehicle_rests_its_lag_further_on_and_the_safe_speed_inverts_it():
    assert rest_distance(3.0, 0.0, LIMITS, 0.4) == pytest.approx(
        trajectory_stop(3.0, 0.0, LIMITS) + 1.2
    )
    for distance in (0.5, 1.5, 4.0, 9.0):
        speed = safe_speed(distance, LIMITS, 0.4)
        assert rest_distance(speed, 0.0, LIMITS, 0.4) == pytest.approx(distance, abs=1e-6)
    assert safe_speed(0.0, LIMITS, 0.4) == 0.0 and safe_speed(-1.0, LIMITS, 0.4) == 0.0


def test_limits_come_from_the_vehicle_and_fall_back_to_px4s_defaults():
    assert BrakingLimits.from_parameters({}) == BrakingLimits(*PX4_DEFAULTS.values())
    read = BrakingLimits.from_parameters({"MPC_ACC_HOR": 2.0, "MPC_JERK_AUTO": math.nan})
    assert read == BrakingLimits(acceleration=2.0, jerk=4.0)
    with pytest.raises(ValueError, match="positive"):
        BrakingLimits(acceleration=0.0)
