"""Where a braking multicopter comes to rest, from the autopilot's own limits (pure).

PX4 flies every goto, and every brake the service asks for, along a jerk-limited trajectory:
its acceleration changes at most ``MPC_JERK_AUTO`` (m/s^3) and stays within
``MPC_ACC_HOR`` (m/s^2). The service reads both from the vehicle at connect
(:data:`PX4_DEFAULTS` until it has) and predicts with them:

* :func:`trajectory_stop` -- the shortest distance in which that trajectory stops from a
  speed ``v`` and an along-track acceleration ``a``: the acceleration first swings from
  ``a`` to the braking limit at the jerk limit, holds it, and swings back to zero as the
  speed reaches zero (while still accelerating, as two seconds into a summon, the vehicle
  gains speed during the first swing: the issue-18 stop aimed on speed alone and was
  overshot by 4 m);
* :func:`rest_distance` -- where the *vehicle* comes to rest: the trajectory's stop plus
  ``lag_s`` seconds of the speed, the distance by which the vehicle runs ahead of its
  trajectory while braking (its velocity controller holds the integral that balanced the
  drag at speed and lets go of it slowly: 0.4 s on PX4's SIH quadrotor, ``docs/safety.md``);
* :func:`safe_speed` -- the fastest speed from which the vehicle rests within a distance: a
  summon's speed at every moment, so that a stop then halts short of the user.

>>> limits = BrakingLimits(acceleration=3.0, jerk=4.0)
>>> round(trajectory_stop(4.0, 0.0, limits), 2)  # 4 m/s, cruising
4.17
>>> round(trajectory_stop(1.5, 3.0, limits), 2)  # 1.5 m/s, still accelerating hard
3.82
>>> round(safe_speed(rest_distance(3.0, 0.0, limits, 0.4), limits, 0.4), 6)
3.0
"""

from __future__ import annotations

import math
from dataclasses import dataclass

PX4_DEFAULTS = {"MPC_ACC_HOR": 3.0, "MPC_JERK_AUTO": 4.0}
"""PX4's defaults for the parameters read at connect (src/modules/mc_pos_control)."""


@dataclass(frozen=True)
class BrakingLimits:
    """The autopilot's trajectory limits: ``acceleration`` (MPC_ACC_HOR, m/s^2) and ``jerk``
    (MPC_JERK_AUTO, m/s^3), both positive."""

    acceleration: float = PX4_DEFAULTS["MPC_ACC_HOR"]
    jerk: float = PX4_DEFAULTS["MPC_JERK_AUTO"]

    def __post_init__(self) -> None:
        for name in ("acceleration", "jerk"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"BrakingLimits.{name} must be a positive number, got {value}")

    @classmethod
    def from_parameters(cls, parameters: dict[str, float]) -> BrakingLimits:
        """From the vehicle's parameters; a missing or unusable one keeps PX4's default."""
        values = dict(PX4_DEFAULTS)
        for name, value in parameters.items():
            if name in values and math.isfinite(value) and value > 0:
                values[name] = value
        return cls(values["MPC_ACC_HOR"], values["MPC_JERK_AUTO"])


def trajectory_stop(speed: float, acceleration: float, limits: BrakingLimits) -> float:
    """Metres a jerk-limited trajectory needs to stop from ``speed`` (>= 0) while
    accelerating at ``acceleration`` along its path (negative: already braking).

    Three phases: jerk ``-j`` until the braking acceleration ``-peak``, ``-peak`` held, jerk
    ``+j`` back to zero acceleration exactly as the speed reaches zero; ``peak`` is the
    limit ``A``, or less when the speed is too low to reach it. A vehicle braking harder
    than that already is taken at ``-peak``.
    """
    j, limit = limits.jerk, limits.acceleration
    v = max(0.0, speed)
    a = max(-limit, min(limit, acceleration))
    # Speed left when the acceleration is back at zero, at the end: v + a^2/2j - peak^2/j.
    peak = min(limit, math.sqrt(max(0.0, j * v + a * a / 2)))
    peak = max(peak, -a)  # braking harder than needed already: ride it out
    hold = max(0.0, (v + a * a / (2 * j) - peak * peak / j) / peak) if peak > 0 else 0.0
    distance = 0.0
    for jerk, duration in ((-j, (a + peak) / j), (0.0, hold), (j, peak / j)):
        distance += v * duration + a * duration**2 / 2 + jerk * duration**3 / 6
        v += a * duration + jerk * duration**2 / 2
        a += jerk * duration
    return max(0.0, distance)


def rest_distance(speed: float, acceleration: float, limits: BrakingLimits, lag_s: float) -> float:
    """Metres ahead where the vehicle comes to rest if it brakes now: the trajectory's stop
    plus ``lag_s`` seconds of ``speed`` (how far the vehicle runs ahead of its trajectory)."""
    return trajectory_stop(speed, acceleration, limits) + lag_s * max(0.0, speed)


def safe_speed(distance: float, limits: BrakingLimits, lag_s: float) -> float:
    """The fastest speed (cruising, not accelerating) from which the vehicle rests within
    ``distance`` metres: the inverse of :func:`rest_distance` (bisection; it increases with
    the speed)."""
    if not distance > 0:
        return 0.0
    low, high = 0.0, 1.0
    while rest_distance(high, 0.0, limits, lag_s) < distance:
        low, high = high, 2 * high
    for _ in range(40):
        middle = (low + high) / 2
        if rest_distance(middle, 0.0, limits, lag_s) < distance:
            low = middle
        else:
            high = middle
    return low


__all__ = ["PX4_DEFAULTS", "BrakingLimits", "rest_distance", "safe_speed", "trajectory_stop"]
