"""The airframe and the controller on their own: equilibria, free fall, ground, step response."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.control import CascadedController, Estimate, Setpoint
from sim.physics import (
    GRAVITY,
    Quadrotor,
    QuadrotorParams,
    State,
    Wind,
    quat_from_euler,
    quat_rotate,
    quat_to_euler,
)

DT = 0.004


def airborne(height: float = 10.0) -> Quadrotor:
    params = QuadrotorParams()
    return Quadrotor(
        params, State(position=(0.0, 0.0, -height), thrust=params.weight, on_ground=False)
    )


def test_hover_thrust_is_an_equilibrium():
    quad = airborne()
    for _ in range(1000):  # 4 s
        quad.step(quad.params.weight, (0.0, 0.0, 0.0), DT)
    s = quad.state
    assert s.position == pytest.approx((0.0, 0.0, -10.0), abs=1e-9)
    assert s.velocity == pytest.approx((0.0, 0.0, 0.0), abs=1e-9)
    assert not s.on_ground


def test_free_fall_follows_gravity_then_reaches_terminal_speed():
    quad = airborne(500.0)
    for _ in range(50):  # 0.2 s with motors off (they spin down in ~0.03 s)
        quad.step(0.0, (0.0, 0.0, 0.0), DT)
    s = quad.state
    # 1/2 g t^2 = 0.196 m and g t = 1.96 m/s, less the spin-down and a little drag.
    assert 0.14 < 500.0 - s.height < 0.197
    assert 1.6 < s.velocity[2] < 1.97
    for _ in range(5000):
        quad.step(0.0, (0.0, 0.0, 0.0), DT)
    p = quad.params
    c, k = p.drag_quadratic, p.drag_linear
    terminal = (-k + math.sqrt(k * k + 4 * c * p.weight)) / (2 * c)  # c v^2 + k v = m g
    assert quad.state.velocity[2] == pytest.approx(terminal, rel=0.01)


def test_ground_contact_stops_the_fall_and_levels_the_airframe():
    quad = airborne(2.0)
    quad.state.attitude = quat_from_euler(0.2, -0.1, 1.0)
    lowest = 0.0
    for _ in range(500):
        quad.step(0.0, (0.0, 0.0, 0.0), DT)
        lowest = max(lowest, quad.state.position[2])
    s = quad.state
    assert lowest <= 0.0  # never below the ground plane
    assert s.on_ground and s.position[2] == 0.0 and s.velocity[2] == 0.0
    roll, pitch, yaw = quat_to_euler(s.attitude)
    assert (roll, pitch) == pytest.approx((0.0, 0.0), abs=1e-9)
    assert yaw == pytest.approx(1.0, abs=1e-6)


def test_lift_off_needs_more_than_weight():
    quad = Quadrotor(QuadrotorParams())
    for _ in range(250):
        quad.step(0.9 * quad.params.weight, (0.0, 0.0, 0.0), DT)
    assert quad.state.on_ground and quad.state.height == 0.0
    for _ in range(250):
        quad.step(1.3 * quad.params.weight, (0.0, 0.0, 0.0), DT)
    assert not quad.state.on_ground and quad.state.height > 0.5


def test_torque_is_limited_and_rates_integrate():
    quad = airborne()
    quad.step(quad.params.weight, (100.0, 0.0, 0.0), DT)  # far beyond max_torque
    expected = quad.params.max_torque[0] / quad.params.inertia[0] * DT
    assert quad.state.rates[0] == pytest.approx(expected, rel=0.01)


def test_battery_drains_faster_with_more_thrust():
    light, heavy = airborne(), airborne()
    for _ in range(2500):
        light.step(light.params.weight, (0, 0, 0), DT)
        heavy.step(1.5 * heavy.params.weight, (0, 0, 0), DT)
    used_light = 1 - light.state.battery_charge
    used_heavy = 1 - heavy.state.battery_charge
    # 10 s of hover at 14 A from 5 Ah is 0.8 % of the pack.
    assert used_light == pytest.approx(10 * 14.6 / (3.6 * 5000), rel=0.05)
    assert used_heavy > 1.6 * used_light
    assert light.battery_voltage() < 16.8


def test_wind_is_seeded_and_pushes_a_passive_airframe():
    def drift(seed):
        wind = Wind((3.0, 0.0, 0.0), gust_std=1.0, rng=np.random.default_rng(seed))
        quad = Quadrotor(
            QuadrotorParams(), State(position=(0, 0, -10), thrust=14.7, on_ground=False), wind
        )
        for _ in range(500):
            quad.step(quad.params.weight, (0, 0, 0), DT)
        return quad.state.position

    assert drift(1) == drift(1)
    assert drift(1) != drift(2)
    assert drift(1)[0] > 0.1  # blown north


def test_quaternion_helpers_round_trip():
    q = quat_from_euler(0.1, -0.2, 2.5)
    assert quat_to_euler(q) == pytest.approx((0.1, -0.2, 2.5))
    # Yaw 90 degrees: body forward is east.
    assert quat_rotate(quat_from_euler(0, 0, math.pi / 2), (1.0, 0.0, 0.0)) == pytest.approx(
        (0, 1, 0)
    )


def fly(setpoint: Setpoint, seconds: float, quad: Quadrotor | None = None):
    quad = quad or airborne(5.0)
    controller = CascadedController(quad.params)
    trace = []
    for k in range(int(seconds / DT)):
        s = quad.state
        estimate = Estimate(s.position, s.velocity, s.attitude, s.rates)
        if k % 5 == 0:
            controller.update_position(estimate, setpoint, 5 * DT)
        thrust, torque = controller.update_attitude(estimate)
        quad.step(thrust, torque, DT)
        trace.append((s.time, *s.position, *s.velocity, *quat_to_euler(s.attitude)))
    return quad, np.array(trace)


def test_position_step_response_settles_without_much_overshoot():
    _quad, trace = fly(Setpoint(north=5.0, east=0.0, down=-5.0), 12.0)
    north = trace[:, 1]
    assert north.max() < 5.0 + 0.25  # overshoot under 5 %
    settled = trace[np.abs(north - 5.0) < 0.25, 0]
    assert settled.size and settled[0] < 6.0  # within 25 cm in under 6 s
    # The last centimetres come slowly: the velocity integral that held the drag on the
    # way lets go at MPC_XY_VEL_I_ACC, as on PX4's SIH quadrotor (docs/sim.md).
    assert np.abs(trace[-250:, 1] - 5.0).max() < 0.2
    assert np.abs(trace[:, 3] + 5.0).max() < 0.1  # altitude held while translating


def test_tilt_and_speed_limits_hold_during_a_long_dash():
    setpoint = Setpoint(north=200.0, east=0.0, down=-5.0, max_speed_xy=5.0)  # MPC_XY_CRUISE
    _, trace = fly(setpoint, 25.0)
    tilt = np.arccos(np.cos(trace[:, 7]) * np.cos(trace[:, 8]))
    assert tilt.max() < math.radians(35) + 0.03
    assert trace[:, 4].max() < 5.3
    assert trace[-1, 4] == pytest.approx(5.0, abs=0.3)


def test_velocity_setpoint_is_tracked():
    _, trace = fly(Setpoint(None, None, -5.0, velocity=(0.0, 2.0, 0.0)), 20.0)
    # The integrator takes up the drag, slowly: 1.6-1.8 m/s after 5-8 s, as PX4 SITL's
    # offboard 2 m/s (../shared/docs/mavlink-zenoh-notes.md).
    assert trace[-1, 5] == pytest.approx(2.0, abs=0.08)
    assert 1.5 < trace[np.searchsorted(trace[:, 0], 6.0), 5] < 1.9


def test_controller_hovers_at_hover_thrust():
    quad, _ = fly(Setpoint(0.0, 0.0, -5.0), 3.0)
    assert quad.state.thrust == pytest.approx(quad.params.weight, rel=0.01)
    assert quad.state.height == pytest.approx(5.0, abs=0.01)
    assert abs(quad.state.acceleration[2] + GRAVITY) < 0.05
