"""Cascaded multicopter controller, shaped after PX4's ``mc_pos_control`` / ``mc_att_control``.

Loops, outermost first (each is a P or PI law on the error of the loop outside it)::

    position  --P-->  velocity setpoint   (speed limits, acceleration-limited slew)
    velocity  --PI--> acceleration setpoint -> thrust vector F = m (a - g), tilt limited
    F, yaw    ------> attitude setpoint q_sp (body z along -F)
    attitude  --P-->  body-rate setpoint   (rate limits)
    rate      --P-->  torque  tau = J k (w_sp - w) + w x J w

Position and velocity run at the control rate (50 Hz by default), attitude and rate at the
physics rate. Gains and limits default to PX4's (``MPC_XY_P``, ``MPC_XY_VEL_P_ACC``,
``MC_ROLL_P``, ``MPC_TILTMAX_AIR``...), rounded. A :class:`Setpoint` says per axis whether the
position or only the velocity is controlled, so one controller serves hold, goto, takeoff,
land, orbit and offboard position/velocity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .physics import (
    GRAVITY,
    QuadrotorParams,
    Quat,
    Vec3,
    quat_from_rotation,
    quat_multiply,
    quat_rotate,
    quat_to_euler,
    wrap_pi,
)


@dataclass(frozen=True)
class ControllerGains:
    """Gains and limits of the cascade (PX4 parameter names in brackets)."""

    position_xy_p: float = 0.95  # MPC_XY_P
    position_z_p: float = 1.0  # MPC_Z_P
    velocity_xy_p: float = 1.8  # MPC_XY_VEL_P_ACC
    velocity_xy_i: float = 0.4  # MPC_XY_VEL_I_ACC
    velocity_z_p: float = 4.0  # MPC_Z_VEL_P_ACC
    velocity_z_i: float = 2.0  # MPC_Z_VEL_I_ACC
    attitude_p: Vec3 = (6.5, 6.5, 2.8)  # MC_ROLL_P, MC_PITCH_P, MC_YAW_P
    rate_p: Vec3 = (25.0, 25.0, 8.0)  # rad/s^2 per rad/s
    max_rates: Vec3 = (math.radians(220), math.radians(220), math.radians(60))
    # MC_ROLLRATE_MAX, MC_PITCHRATE_MAX, MPC_YAWRAUTO_MAX (auto modes)
    tilt_max: float = math.radians(35)  # MPC_TILTMAX_AIR (PX4 default 45)
    acceleration_xy_max: float = 3.0  # MPC_ACC_HOR
    acceleration_up_max: float = 4.0  # MPC_ACC_UP_MAX
    acceleration_down_max: float = 3.0  # MPC_ACC_DOWN_MAX
    integrator_limit: float = 9.81
    """m/s^2 an integrator may contribute (PX4 bounds the vertical one by g; the horizontal
    ones hold the drag at speed: 5 m/s^2 at 5 m/s on the SIH-like airframe)."""
    min_thrust_ratio: float = 0.12
    """Collective thrust floor in flight, as a fraction of max thrust (MPC_THR_MIN)."""
    idle_thrust_ratio: float = 0.05
    """Armed on the ground: motors spinning at idle."""


@dataclass
class Setpoint:
    """What the autopilot asks of the controller for one control step.

    A ``None`` position component means "velocity only" on that axis; horizontal position is
    either both ``north`` and ``east`` or neither. Velocities are feed-forward when the
    position is set, and the setpoint itself when it is not. Angles in radians, NED.
    """

    north: float | None = None
    east: float | None = None
    down: float | None = None
    velocity: Vec3 = (0.0, 0.0, 0.0)
    yaw: float | None = None
    """``None`` keeps the current heading."""
    yaw_rate: float = 0.0
    max_speed_xy: float = 12.0  # MPC_XY_VEL_MAX
    max_speed_up: float = 3.0  # MPC_Z_VEL_MAX_UP
    max_speed_down: float = 1.5  # MPC_Z_VEL_MAX_DN
    acceleration: Vec3 | None = None
    """Fly this acceleration (NED, m/s^2) with no position or velocity loop; the velocity
    integral is cleared, as PX4 clears it when no horizontal velocity is controlled."""


@dataclass
class Estimate:
    """What the controller knows of the vehicle (the estimator's output), NED."""

    position: Vec3
    velocity: Vec3
    attitude: Quat
    rates: Vec3


def _clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


class CascadedController:
    """The position / velocity / attitude / rate cascade.

    Call :meth:`update_position` at the control rate and :meth:`update_attitude` at the
    physics rate; the latter returns ``(thrust N, torque N m)`` for :meth:`Quadrotor.step`.

    Parameters
    ----------
    params : QuadrotorParams
        The airframe (mass, inertia, max thrust) the controller is tuned for.
    gains : ControllerGains, optional
    """

    def __init__(self, params: QuadrotorParams, gains: ControllerGains | None = None):
        self.params = params
        self.gains = gains if gains is not None else ControllerGains()
        self.reset()

    def reset(self) -> None:
        """Forget integrators and slews (on arming, on the ground)."""
        self.velocity_setpoint: Vec3 = (0.0, 0.0, 0.0)
        self.acceleration_setpoint: Vec3 = (0.0, 0.0, 0.0)
        self._integral = [0.0, 0.0, 0.0]
        self._thrust_vector: Vec3 = (0.0, 0.0, -self.params.weight)
        self.attitude_setpoint: Quat = (1.0, 0.0, 0.0, 0.0)
        self.rate_setpoint: Vec3 = (0.0, 0.0, 0.0)
        self._yaw_hold: float | None = None
        self._yaw_setpoint = 0.0
        self._yaw_rate_ff = 0.0
        self._mode = "off"

    # -- outer loops ---------------------------------------------------------------------------

    def update_position(self, estimate: Estimate, setpoint: Setpoint, dt: float) -> None:
        """Position and velocity loops: set the thrust vector and attitude setpoint."""
        g = self.gains
        self._mode = "fly"
        pn, pe, pd = estimate.position
        vn, ve, vd = estimate.velocity
        ffn, ffe, ffd = setpoint.velocity

        if setpoint.acceleration is not None:  # offboard acceleration: no outer loops
            self._integral = [0.0, 0.0, 0.0]
            self.velocity_setpoint = (vn, ve, vd)
            acc = list(setpoint.acceleration)
            self.acceleration_setpoint = (acc[0], acc[1], acc[2])
            self._thrust(acc, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
            self._heading(estimate, setpoint, dt)
            return

        # Position -> velocity setpoint.
        if setpoint.north is not None and setpoint.east is not None:
            en, ee = setpoint.north - pn, setpoint.east - pe
            svn, sve = ffn + g.position_xy_p * en, ffe + g.position_xy_p * ee
        else:
            svn, sve = ffn, ffe
        speed = math.hypot(svn, sve)
        if speed > setpoint.max_speed_xy:
            svn, sve = svn * setpoint.max_speed_xy / speed, sve * setpoint.max_speed_xy / speed
        svd = ffd + (g.position_z_p * (setpoint.down - pd) if setpoint.down is not None else 0.0)
        svd = _clip(svd, -setpoint.max_speed_up, setpoint.max_speed_down)

        # Slew the velocity setpoint within the acceleration limits (a crude jerk-free
        # stand-in for PX4's trajectory generator); its rate of change is feed-forward.
        on, oe, od = self.velocity_setpoint
        dn, de = svn - on, sve - oe
        step = math.hypot(dn, de)
        limit = g.acceleration_xy_max * dt
        if step > limit:
            dn, de = dn * limit / step, de * limit / step
        dd = _clip(svd - od, -g.acceleration_up_max * dt, g.acceleration_down_max * dt)
        vsp = (on + dn, oe + de, od + dd)
        self.velocity_setpoint = vsp
        ff_acc = (dn / dt, de / dt, dd / dt)

        # Velocity -> acceleration (PI plus feed-forward), integrators clamped.
        err = (vsp[0] - vn, vsp[1] - ve, vsp[2] - vd)
        kp = (g.velocity_xy_p, g.velocity_xy_p, g.velocity_z_p)
        ki = (g.velocity_xy_i, g.velocity_xy_i, g.velocity_z_i)
        acc = [0.0, 0.0, 0.0]
        for i in range(3):
            self._integral[i] = _clip(
                self._integral[i] + ki[i] * err[i] * dt, -g.integrator_limit, g.integrator_limit
            )
            acc[i] = ff_acc[i] + kp[i] * err[i] + self._integral[i]
        self.acceleration_setpoint = (acc[0], acc[1], acc[2])
        self._thrust(acc, err, (ki[0] * dt, ki[1] * dt, ki[2] * dt))
        self._heading(estimate, setpoint, dt)

    def _thrust(self, acc: list[float], err: Vec3, ki_dt: Vec3) -> None:
        """Acceleration -> thrust vector F = m (a - g), vertical first, then tilt limit."""
        g = self.gains
        m = self.params.mass
        fd = m * (acc[2] - GRAVITY)
        fd = _clip(fd, -0.95 * self.params.max_thrust, -g.min_thrust_ratio * self.params.max_thrust)
        fn, fe = m * acc[0], m * acc[1]
        horizontal = math.hypot(fn, fe)
        horizontal_max = -fd * math.tan(g.tilt_max)
        if horizontal > horizontal_max:
            fn, fe = fn * horizontal_max / horizontal, fe * horizontal_max / horizontal
            # Anti-windup: stop integrating horizontally while the tilt saturates.
            self._integral[0] -= ki_dt[0] * err[0]
            self._integral[1] -= ki_dt[1] * err[1]
        self._thrust_vector = (fn, fe, fd)

    def _heading(self, estimate: Estimate, setpoint: Setpoint, dt: float) -> None:
        """Heading: the setpoint's yaw, else the heading held (turned at ``yaw_rate``)."""
        yaw_now = quat_to_euler(estimate.attitude)[2]
        if setpoint.yaw is None:
            if self._yaw_hold is None:
                self._yaw_hold = yaw_now
            self._yaw_hold = wrap_pi(self._yaw_hold + setpoint.yaw_rate * dt)
            self._yaw_setpoint = self._yaw_hold
        else:
            self._yaw_hold = None
            self._yaw_setpoint = setpoint.yaw
        self._yaw_rate_ff = setpoint.yaw_rate
        self.attitude_setpoint = attitude_from_thrust(self._thrust_vector, self._yaw_setpoint)

    def idle(self, spinning: bool) -> None:
        """On the ground: motors off (``spinning=False``) or at idle; integrators reset."""
        self.reset()
        self._mode = "idle" if spinning else "off"

    # -- inner loops ---------------------------------------------------------------------------

    def update_attitude(self, estimate: Estimate) -> tuple[float, Vec3]:
        """Attitude and rate loops: ``(collective thrust N, body torque N m)``."""
        p = self.params
        g = self.gains
        if self._mode != "fly":
            thrust = g.idle_thrust_ratio * p.max_thrust if self._mode == "idle" else 0.0
            return thrust, (0.0, 0.0, 0.0)
        q = estimate.attitude
        # Collective thrust: the demanded force projected on the current body -z axis.
        zb = quat_rotate(q, (0.0, 0.0, 1.0))
        fn, fe, fd = self._thrust_vector
        thrust = max(0.0, -(fn * zb[0] + fe * zb[1] + fd * zb[2]))

        # Attitude error in the body frame: q_e = q^-1 q_sp, rate setpoint 2 k q_e.xyz.
        sp = self.attitude_setpoint
        qe = quat_multiply((q[0], -q[1], -q[2], -q[3]), sp)
        sign = 1.0 if qe[0] >= 0.0 else -1.0
        wsp = [0.0, 0.0, 0.0]
        for i in range(3):
            wsp[i] = _clip(
                2.0 * sign * qe[i + 1] * g.attitude_p[i], -g.max_rates[i], g.max_rates[i]
            )
        wsp[2] += self._yaw_rate_ff * zb[2]  # yaw-rate feed-forward about body z
        self.rate_setpoint = (wsp[0], wsp[1], wsp[2])

        # Rates -> torque: tau = J k (w_sp - w) + w x J w.
        jx, jy, jz = p.inertia
        wx, wy, wz = estimate.rates
        torque = (
            jx * g.rate_p[0] * (wsp[0] - wx) + wy * wz * (jz - jy),
            jy * g.rate_p[1] * (wsp[1] - wy) + wz * wx * (jx - jz),
            jz * g.rate_p[2] * (wsp[2] - wz) + wx * wy * (jy - jx),
        )
        return thrust, torque


def attitude_from_thrust(force: Vec3, yaw: float) -> Quat:
    """The attitude whose body ``-z`` points along ``force`` (NED) with heading ``yaw``."""
    fn, fe, fd = force
    norm = math.sqrt(fn * fn + fe * fe + fd * fd)
    if norm < 1e-6:
        fn, fe, fd, norm = 0.0, 0.0, -1.0, 1.0
    zb = (-fn / norm, -fe / norm, -fd / norm)
    yc = (-math.sin(yaw), math.cos(yaw), 0.0)
    # xb = yc x zb, normalised; yb = zb x xb.
    xb = (
        yc[1] * zb[2] - yc[2] * zb[1],
        yc[2] * zb[0] - yc[0] * zb[2],
        yc[0] * zb[1] - yc[1] * zb[0],
    )
    n = math.sqrt(xb[0] ** 2 + xb[1] ** 2 + xb[2] ** 2)
    xb = (xb[0] / n, xb[1] / n, xb[2] / n)
    yb = (
        zb[1] * xb[2] - zb[2] * xb[1],
        zb[2] * xb[0] - zb[0] * xb[2],
        zb[0] * xb[1] - zb[1] * xb[0],
    )
    return quat_from_rotation(xb, yb, zb)
