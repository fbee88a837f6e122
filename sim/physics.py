"""Rigid-body quadrotor physics: the "plant" the autopilot flies.

Model
-----
State in the local NED frame (north, east, down; metres, origin at home on the ground):
position ``p``, velocity ``v``, attitude quaternion ``q`` (body FRD -> NED, ``w, x, y, z``),
body angular rate ``w_b`` (rad/s), collective thrust ``T`` (N) and battery charge.

* Translation: ``m dv/dt = R(q) [0, 0, -T] + m g e_down - c_d |v_air| v_air - c_l v_air``
  with ``v_air = v - wind``; drag is quadratic plus a small linear term.
* Rotation: ``J dw/dt = tau - w x J w`` with ``tau`` clipped to what the motors can give
  (``max_torque``); ``dq/dt = 1/2 q (0, w)``.
* Motors: collective thrust follows its command with a first-order lag
  (``motor_time_constant``), ``0 <= T <= max_thrust``.
* Ground: a flat plane at ``down = 0``. In contact the normal force cancels the downward
  velocity, friction stops sliding and the airframe sits level (yaw kept).
* Battery: current ``I = idle_current + hover_current (T / T_hover)^1.5`` drains the
  capacity; voltage falls linearly from full to empty with state of charge.

Integration is semi-implicit Euler at a fixed step (``dt``, 250 Hz by default): velocities
first, then positions with the new velocities, which is stable for this stiffness.

The per-step arithmetic is plain Python floats on purpose: for 3-vectors this is several
times faster than numpy, and the simulator's speed (hundreds of simulated seconds per wall
second) is what makes the behaviour recordings and the tests cheap. Random draws come only
from a seeded :class:`numpy.random.Generator`, drawn in blocks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

GRAVITY = 9.80665
"""Standard gravity, m/s^2."""

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]


# ---------------------------------------------------------------------------------------------
# Small vector and quaternion helpers (w, x, y, z; body -> NED).
# ---------------------------------------------------------------------------------------------


def quat_multiply(a: Quat, b: Quat) -> Quat:
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def quat_normalise(q: Quat) -> Quat:
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    return (q[0] / n, q[1] / n, q[2] / n, q[3] / n)


def quat_rotate(q: Quat, v: Vec3) -> Vec3:
    """Rotate body vector ``v`` into NED with ``q`` (``R(q) v``)."""
    w, x, y, z = q
    vx, vy, vz = v
    # t = 2 q_vec x v ; v' = v + w t + q_vec x t
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (
        vx + w * tx + (y * tz - z * ty),
        vy + w * ty + (z * tx - x * tz),
        vz + w * tz + (x * ty - y * tx),
    )


def quat_from_euler(roll: float, pitch: float, yaw: float) -> Quat:
    """Quaternion for ZYX (yaw, pitch, roll) Euler angles in radians."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


def quat_to_euler(q: Quat) -> Vec3:
    """ZYX Euler angles ``(roll, pitch, yaw)`` in radians."""
    w, x, y, z = q
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def quat_from_rotation(xb: Vec3, yb: Vec3, zb: Vec3) -> Quat:  # columns of R (body axes in NED)
    """Quaternion of the rotation matrix whose columns are the body axes ``xb, yb, zb``."""
    m00, m10, m20 = xb
    m01, m11, m21 = yb
    m02, m12, m22 = zb
    trace = m00 + m11 + m22
    if trace > 0.0:
        s = 0.5 / math.sqrt(trace + 1.0)
        return (0.25 / s, (m21 - m12) * s, (m02 - m20) * s, (m10 - m01) * s)
    if m00 > m11 and m00 > m22:
        s = 2.0 * math.sqrt(1.0 + m00 - m11 - m22)
        return ((m21 - m12) / s, 0.25 * s, (m01 + m10) / s, (m02 + m20) / s)
    if m11 > m22:
        s = 2.0 * math.sqrt(1.0 + m11 - m00 - m22)
        return ((m02 - m20) / s, (m01 + m10) / s, 0.25 * s, (m12 + m21) / s)
    s = 2.0 * math.sqrt(1.0 + m22 - m00 - m11)
    return ((m10 - m01) / s, (m02 + m20) / s, (m12 + m21) / s, 0.25 * s)


def wrap_pi(angle: float) -> float:
    """Wrap an angle to ``[-pi, pi)``."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


# ---------------------------------------------------------------------------------------------
# Parameters and state
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class QuadrotorParams:
    """Physical constants of a small (≈1.5 kg, 450 mm class) quadrotor.

    The defaults are close to the 3DR Iris that PX4's SITL models fly.
    """

    mass: float = 1.5
    """kg."""
    inertia: Vec3 = (0.029, 0.029, 0.055)
    """Principal moments of inertia ``Jxx, Jyy, Jzz``, kg m^2."""
    thrust_to_weight: float = 2.0
    """Maximum collective thrust over weight."""
    max_torque: Vec3 = (1.2, 1.2, 0.25)
    """Torque the motors can produce about each body axis, N m."""
    motor_time_constant: float = 0.03
    """First-order lag of collective thrust, s."""
    drag_quadratic: float = 0.045
    """Quadratic translational drag against the air, N / (m/s)^2."""
    drag_linear: float = 0.08
    """Linear translational drag against the air (rotor induced drag), N / (m/s)."""
    ground_damping: float = 1.5
    """Horizontal damping of the velocity over the ground, N / (m/s): 1 m/s^2 per m/s, the
    first-order drag of PX4's SIH quadrotor (SIH_KDV 1.0 on 1 kg, on the velocity over the
    ground: SIH has no wind). It sets how a braking vehicle runs ahead of its trajectory
    (the velocity loop's integral holds it at speed and lets go slowly), so the simulator
    stops as PX4 SITL does (``docs/sim.md``); kept apart from the air drag so that wind
    pushes the vehicle no harder than before. Terminal speed ≈ 6 m/s at 35°."""
    rotational_damping: float = 0.005
    """Aerodynamic damping of body rates, N m / (rad/s)."""
    battery_capacity_mah: float = 5000.0
    battery_cells: int = 4
    hover_current: float = 14.0
    """Current drawn at hover thrust, A (≈ 20 min endurance with 5 Ah)."""
    idle_current: float = 0.6
    """Avionics and idling motors, A."""
    cell_full_v: float = 4.2
    cell_empty_v: float = 3.5

    @property
    def weight(self) -> float:
        return self.mass * GRAVITY

    @property
    def max_thrust(self) -> float:
        return self.thrust_to_weight * self.weight


@dataclass
class State:
    """The true (not estimated) state of the airframe, local NED, SI units."""

    position: Vec3 = (0.0, 0.0, 0.0)
    velocity: Vec3 = (0.0, 0.0, 0.0)
    attitude: Quat = (1.0, 0.0, 0.0, 0.0)
    rates: Vec3 = (0.0, 0.0, 0.0)
    thrust: float = 0.0
    acceleration: Vec3 = (0.0, 0.0, 0.0)
    """Last specific force excluding gravity (what an accelerometer would read, NED)."""
    on_ground: bool = True
    battery_charge: float = 1.0
    """State of charge, 0..1."""
    battery_current: float = 0.0
    time: float = 0.0
    """Simulated seconds since start."""

    def euler(self) -> Vec3:
        return quat_to_euler(self.attitude)

    @property
    def height(self) -> float:
        """Metres above the ground plane."""
        return -self.position[2]


@dataclass
class Wind:
    """Mean wind plus Ornstein-Uhlenbeck gusts (NED, m/s), seeded.

    ``gust_std`` is the stationary standard deviation of each gust component and
    ``gust_time_constant`` its correlation time.
    """

    mean: Vec3 = (0.0, 0.0, 0.0)
    gust_std: float = 0.0
    gust_time_constant: float = 2.0
    rng: np.random.Generator = field(default_factory=lambda: np.random.default_rng(0))
    _gust: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    _draws: np.ndarray = field(default_factory=lambda: np.empty((0, 3)))
    _next: int = 0

    def step(self, dt: float) -> Vec3:
        if self.gust_std > 0.0:
            if self._next >= len(self._draws):
                self._draws = self.rng.standard_normal((4096, 3))
                self._next = 0
            n = self._draws[self._next]
            self._next += 1
            # x' = -x / tau + sigma sqrt(2 / tau) xi   (exact-variance discretisation)
            a = math.exp(-dt / self.gust_time_constant)
            b = self.gust_std * math.sqrt(1.0 - a * a)
            g = self._gust
            g[0] = a * g[0] + b * n[0]
            g[1] = a * g[1] + b * n[1]
            g[2] = a * g[2] + 0.3 * b * n[2]  # vertical gusts are weaker near the ground
        g = self._gust
        m = self.mean
        return (m[0] + g[0], m[1] + g[1], m[2] + g[2])


class Quadrotor:
    """The airframe: integrates :class:`State` one fixed step at a time.

    Parameters
    ----------
    params : QuadrotorParams
    state : State, optional
        Initial state (default: at rest on the ground at the origin).
    wind : Wind, optional
        Wind model (default: still air).

    Examples
    --------
    >>> quad = Quadrotor(QuadrotorParams())
    >>> for _ in range(250):  # one second at exactly the weight's thrust: it stays put
    ...     _ = quad.step(quad.params.weight, (0.0, 0.0, 0.0), 0.004)
    >>> abs(quad.state.height) < 1e-3
    True
    """

    def __init__(
        self, params: QuadrotorParams, state: State | None = None, wind: Wind | None = None
    ):
        self.params = params
        self.state = state if state is not None else State()
        self.wind = wind if wind is not None else Wind()
        self.wind_now: Vec3 = (0.0, 0.0, 0.0)
        self._hover_thrust = params.weight

    def step(self, thrust_command: float, torque_command: Vec3, dt: float) -> State:
        """Advance the airframe by ``dt`` seconds under a thrust (N) and torque (N m) demand."""
        p = self.params
        s = self.state
        # Motors: first-order lag towards the (saturated) demand.
        demand = min(max(thrust_command, 0.0), p.max_thrust)
        thrust = s.thrust + (demand - s.thrust) * min(1.0, dt / p.motor_time_constant)

        # Rotation: J dw = tau - w x J w - c w.
        jx, jy, jz = p.inertia
        tx = min(max(torque_command[0], -p.max_torque[0]), p.max_torque[0])
        ty = min(max(torque_command[1], -p.max_torque[1]), p.max_torque[1])
        tz = min(max(torque_command[2], -p.max_torque[2]), p.max_torque[2])
        wx, wy, wz = s.rates
        damp = p.rotational_damping
        ax = (tx - (wy * wz * (jz - jy)) - damp * wx) / jx
        ay = (ty - (wz * wx * (jx - jz)) - damp * wy) / jy
        az = (tz - (wx * wy * (jy - jx)) - damp * wz) / jz
        wx += ax * dt
        wy += ay * dt
        wz += az * dt
        q = s.attitude
        half = 0.5 * dt
        q = quat_normalise(quat_multiply(q, (1.0, wx * half, wy * half, wz * half)))

        # Translation.
        wind = self.wind.step(dt)
        self.wind_now = wind
        vn, ve, vd = s.velocity
        rn, re, rd = vn - wind[0], ve - wind[1], vd - wind[2]
        speed = math.sqrt(rn * rn + re * re + rd * rd)
        k = p.drag_quadratic * speed + p.drag_linear
        fn, fe, fd = quat_rotate(q, (0.0, 0.0, -thrust))
        fn -= k * rn + p.ground_damping * vn
        fe -= k * re + p.ground_damping * ve
        fd -= k * rd
        m = p.mass
        acc = (fn / m, fe / m, fd / m)
        vn += acc[0] * dt
        ve += acc[1] * dt
        vd += (acc[2] + GRAVITY) * dt
        pn, pe, pd = s.position
        pn += vn * dt
        pe += ve * dt
        pd += vd * dt

        # Ground contact: a rigid plane at down = 0.
        on_ground = False
        if pd >= 0.0:
            pd = 0.0
            if vd > 0.0:
                vd = 0.0
            lift = thrust * (1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2]))  # thrust . up
            if lift < p.weight:
                on_ground = True
                acc = (acc[0], acc[1], -GRAVITY)
                # Friction: sliding stops within a few tens of milliseconds.
                friction = math.exp(-dt / 0.05)
                vn *= friction
                ve *= friction
                # The feet hold the airframe level; yaw is kept.
                yaw = quat_to_euler(q)[2]
                q = quat_from_euler(0.0, 0.0, yaw)
                wx = wy = 0.0
                wz *= friction

        # Battery: current grows with thrust^1.5 (momentum theory: power ~ T^1.5).
        ratio = thrust / self._hover_thrust
        current = p.idle_current + p.hover_current * ratio * math.sqrt(ratio) if thrust > 0 else 0.0
        if s.thrust <= 0.0 and thrust_command <= 0.0:
            current = 0.2  # disarmed: the flight controller alone
        charge = s.battery_charge - current * dt / (3.6 * p.battery_capacity_mah)

        s.position = (pn, pe, pd)
        s.velocity = (vn, ve, vd)
        s.attitude = q
        s.rates = (wx, wy, wz)
        s.thrust = thrust
        s.acceleration = acc
        s.on_ground = on_ground
        s.battery_charge = max(0.0, charge)
        s.battery_current = current
        s.time += dt
        return s

    def battery_voltage(self) -> float:
        p = self.params
        cell = p.cell_empty_v + (p.cell_full_v - p.cell_empty_v) * self.state.battery_charge
        # Sag under load: ≈ 15 mOhm pack resistance.
        return p.battery_cells * cell - 0.015 * self.state.battery_current
