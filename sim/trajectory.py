"""PX4's horizontal goto trajectory, as Hold flies it (FlightTaskAuto + PositionSmoothing).

PX4 does not fly a goto (DO_REPOSITION) or a brake straight at the controller: it feeds the
position controller a trajectory whose acceleration changes at most ``jerk`` (MPC_JERK_AUTO,
4 m/s^3) and stays within ``acceleration`` (MPC_ACC_HOR, 3 m/s^2). Each step the trajectory
heads for the target at the fastest speed from which it can still stop there,
:func:`max_speed_from_distance` (PX4's ``computeMaxSpeedFromDistance``, conservative by the
jerk term), capped at the cruise speed, and moves its velocity towards that at the jerk and
acceleration limits. Consequences PX4 SITL showed and this reproduces:

* a goto slows down well before its target and creeps into it (the speed falls linearly
  with the distance in the last metre: 8 m took 8.4-9.8 s);
* a target nearer than the trajectory can stop (a reposition to "here" at 4 m/s) is
  overshot, and the trajectory turns back to it;
* the trajectory keeps its state when a new target comes in the same mode (a goto, a brake
  within Hold); it starts from the vehicle's state when Hold is entered from another mode.

The vehicle lags its trajectory through the position and velocity loops (:mod:`sim.control`):
while braking from speed it runs ahead of it, because the velocity integral that balanced
the drag lets go slowly, and is then pulled back (PX4's SIH quadrotor: 0.5-1.2 m from
3-4 m/s).
"""

from __future__ import annotations

import math


def max_speed_from_distance(jerk: float, acceleration: float, distance: float) -> float:
    """The fastest speed from which PX4 plans to stop within ``distance`` metres.

    >>> round(max_speed_from_distance(4.0, 3.0, 8.667), 2)  # 4 m/s needs 8.7 m
    4.0
    """
    b = 4.0 * acceleration * acceleration / jerk
    return 0.5 * (-b + math.sqrt(b * b + 8.0 * acceleration * max(0.0, distance)))


class GotoTrajectory:
    """The trajectory state (north, east position, velocity, acceleration), stepped."""

    def __init__(self) -> None:
        self.position = (0.0, 0.0)
        self.velocity = (0.0, 0.0)
        self.acceleration = (0.0, 0.0)

    def reset(self, position: tuple[float, float], velocity: tuple[float, float]) -> None:
        """Start from the vehicle's state (Hold entered from another mode, on the ground)."""
        self.position, self.velocity, self.acceleration = position, velocity, (0.0, 0.0)

    def step(
        self, target: tuple[float, float], cruise: float, limit: float, j: float, dt: float
    ) -> None:
        """Advance ``dt`` seconds towards ``target`` at no more than ``cruise`` m/s, within
        the acceleration ``limit`` (m/s^2) and the jerk ``j`` (m/s^3)."""
        (pn, pe), (vn, ve), (an, ae) = self.position, self.velocity, self.acceleration
        dn, de = target[0] - pn, target[1] - pe
        distance = math.hypot(dn, de)
        speed = min(cruise, max_speed_from_distance(j, limit, distance))
        wn, we = (dn / distance * speed, de / distance * speed) if distance > 1e-6 else (0.0, 0.0)
        # The acceleration that reaches the wanted velocity in time to ramp back to zero.
        en, ee = wn - vn, we - ve
        error = math.hypot(en, ee)
        want = min(limit, math.sqrt(2.0 * j * error)) / error if error > 1e-9 else 0.0
        cn, ce = en * want - an, ee * want - ae
        change = math.hypot(cn, ce)
        if change > j * dt:
            cn, ce = cn * j * dt / change, ce * j * dt / change
        an, ae = an + cn, ae + ce
        vn, ve = vn + an * dt, ve + ae * dt
        self.acceleration, self.velocity = (an, ae), (vn, ve)
        self.position = (pn + vn * dt, pe + ve * dt)
