"""The simulator brakes as PX4 SITL does (in-process; the PX4 figures are in docs/safety.md,
measured on PX4's SIH quadrotor from 1-4 m/s with /work's brake trials, and docs/sim.md).

PX4 flies a goto and every brake along a jerk-limited trajectory (MPC_ACC_HOR 3 m/s^2,
MPC_JERK_AUTO 4 m/s^3) and the vehicle runs ahead of that trajectory while it brakes (its
velocity integral held the drag at speed). What the service's stop relies on, or guards
against, is checked here."""

from __future__ import annotations

import math

import pytest

from service.braking import BrakingLimits, trajectory_stop
from sim.px4_types import AutopilotConfig, FlightMode, OffboardSetpoint, Result
from sim.trajectory import max_speed_from_distance
from sim.vehicle import SimulatedVehicle, VehicleConfig


def cruising(speed: float) -> SimulatedVehicle:
    """A vehicle flying north at ``speed`` on a long goto, in Hold."""
    v = SimulatedVehicle(VehicleConfig(autopilot=AutopilotConfig(estimator_ready_s=0.1)))
    v.place_in_air(0.0, 0.0, 3.0)
    v.advance(1.0)
    assert v.autopilot.reposition(200.0, 0.0, None, speed=speed).result == Result.ACCEPTED
    v.advance(12.0)  # the velocity integral takes up the drag
    assert v.estimate.velocity[0] == pytest.approx(speed, abs=0.15)
    return v


def along(v: SimulatedVehicle, seconds: float) -> list[tuple[float, float]]:
    """North position and speed, every control step, for ``seconds``."""
    trace = []
    for _ in range(round(seconds / 0.02)):
        v.advance(0.02)
        trace.append((v.estimate.position[0], v.estimate.velocity[0]))
    return trace


def back_travel(trace: list[tuple[float, float]]) -> tuple[float, float]:
    """(furthest point, how far back from it the vehicle came) along north."""
    furthest = max(north for north, _ in trace)
    after = trace[[north for north, _ in trace].index(furthest) :]
    return furthest, furthest - min(north for north, _ in after)


def test_a_goto_is_flown_no_faster_than_px4_plans_to_stop_at_its_target():
    v = SimulatedVehicle(VehicleConfig(autopilot=AutopilotConfig(estimator_ready_s=0.1)))
    v.place_in_air(0.0, 0.0, 3.0)
    v.advance(1.0)
    v.autopilot.reposition(12.0, 0.0, None)
    for north, speed in along(v, 12.0):
        planned = max_speed_from_distance(4.0, 3.0, 12.0 - north)
        assert speed < max(planned, 0.1) + 0.8  # the vehicle lags its trajectory a little
    assert v.estimate.position[0] == pytest.approx(12.0, abs=0.6)  # and creeps into it


def test_a_reposition_short_of_where_the_vehicle_can_stop_is_overshot_and_flown_back():
    """PX4 SITL from 3.8-3.9 m/s, aimed at the trajectory's own stop (4 m on): it went 5.5 m
    and came back 0.95 m. The simulator does the same, for the same reason."""
    v = cruising(4.0)
    start = v.estimate.position[0]
    aim = start + trajectory_stop(v.estimate.velocity[0], 0.0, BrakingLimits())
    v.autopilot.reposition(aim, 0.0, None)
    furthest, back = back_travel(along(v, 12.0))
    assert 0.8 < furthest - aim < 2.0
    assert 0.5 < back < 1.6  # PX4: 0.95 m back within 12 s


def test_a_reposition_with_no_position_pauses_at_px4s_stop_point():
    """DO_REPOSITION with latitude, longitude, altitude and yaw all NaN: PX4's navigator
    aims v^2 / 2a + 0.6 v ahead (preproject_stop_point)."""
    v = cruising(3.0)
    speed, start = v.estimate.velocity[0], v.estimate.position[0]
    assert v.autopilot.pause().result == Result.ACCEPTED
    assert v.autopilot._target[0] - start == pytest.approx(speed**2 / 6 + 0.6 * speed, abs=0.05)


def test_hold_entered_from_an_instant_of_offboard_brakes_without_coming_back():
    """The service's stop: an acceleration-only setpoint, Offboard for 0.1 s, then Hold.
    PX4 SITL from 3.9 m/s: 5.5 m on, 0.02 m back (a reposition alone: 0.5-1.2 m back)."""
    v = cruising(4.0)
    ap = v.autopilot
    start = v.estimate.position[0]
    ap.offboard_setpoint(
        OffboardSetpoint(None, None, None, (0.0, 0.0, 0.0), None, 0.0, ap.link_now, (0, 0, 0))
    )
    assert ap.start_offboard().result == Result.ACCEPTED
    v.advance(0.1)
    assert v.controller._integral[:2] == [0.0, 0.0]  # the drag it held is let go at once
    assert ap.hold().result == Result.ACCEPTED and ap.mode is FlightMode.HOLD
    furthest, back = back_travel(along(v, 12.0))
    assert 4.5 < furthest - start < 6.5
    assert back < 0.3
    assert abs(v.estimate.velocity[0]) < 0.1


def test_hold_while_holding_brakes_nothing_and_px4s_limits_can_be_read():
    v = cruising(3.0)
    assert v.autopilot.hold().result == Result.ACCEPTED  # ignored: the goto goes on
    v.advance(1.0)
    assert v.estimate.velocity[0] > 2.5
    config = v.autopilot.config
    assert (config.acceleration_xy, config.jerk_auto) == (3.0, 4.0)
    assert math.isclose(max_speed_from_distance(4.0, 3.0, 0.0), 0.0, abs_tol=1e-12)
