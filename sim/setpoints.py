"""Setpoint generators: what each flight mode asks the position controller for.

Pure functions of the autopilot's targets and the vehicle's estimate; the mode machine
(:mod:`sim.autopilot`) chooses which one runs and when a mode is done. NED frame, metres,
metres per second, radians.

* Hold / goto: fly to the target at the target speed and stop there.
* Land: descend at :func:`descent_speed` above the target's horizontal position.
* Return to launch (:func:`rtl_setpoint`): climb to the return altitude, fly home, descend.
* Orbit (:func:`orbit_setpoint`): a rotating velocity along the tangent of the circle plus a
  radial correction towards it, at the orbit's height; the controller's slew of this
  rotating setpoint supplies the centripetal acceleration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .control import Estimate, Setpoint
from .physics import quat_to_euler
from .px4_types import AutopilotConfig


@dataclass(frozen=True)
class Orbit:
    """A DO_ORBIT being flown: centre, height, radius, speed, sense and yaw behaviour.

    ``direction`` is +1 clockwise seen from above (north -> east), -1 anticlockwise;
    ``yaw_behaviour`` is MAVLink's ORBIT_YAW_BEHAVIOUR (0 front to centre, 1 hold the
    initial heading, 3 front along the tangent, else uncontrolled).
    """

    north: float
    east: float
    down: float
    radius: float
    speed: float
    direction: float
    yaw_behaviour: int
    initial_yaw: float


def brake_point(estimate: Estimate, config: AutopilotConfig) -> tuple[float, float, float]:
    """Where PX4's Hold aims when entered from another mode: ``v^2 / 2a + 0.6 v`` ahead
    (navigator's ``preproject_stop_point``: its braking distance with a 0.6 s delay)."""
    p, v = estimate.position, estimate.velocity
    reach = math.hypot(v[0], v[1]) / (2 * config.acceleration_xy) + 0.6  # seconds of v
    return (p[0] + v[0] * reach, p[1] + v[1] * reach, p[2])


def descent_speed(config: AutopilotConfig, height: float) -> float:
    """Crawl below ``land_crawl_altitude`` metres above home, land speed below
    ``land_slow_altitude``, descent speed above it."""
    if height < config.land_crawl_altitude:
        return config.land_crawl_speed
    return config.land_speed if height < config.land_slow_altitude else config.descent_speed


def rtl_setpoint(
    phase: str,
    target: tuple[float, float, float],
    home: tuple[float, float, float],
    estimate: Estimate,
    config: AutopilotConfig,
    height: float,
) -> tuple[Setpoint, str]:
    """The return-to-launch setpoint in ``phase`` (climb, return, descend) and the next phase.

    ``target`` is the climb point above where the return began, at the return altitude.
    """
    p = estimate.position
    hn, he, _ = home
    n, e, d = target
    if phase == "climb":
        return Setpoint(n, e, d), "return" if p[2] - d < 0.3 else "climb"
    if phase == "return":
        arrived = (
            math.hypot(p[0] - hn, p[1] - he) < 0.5 and math.hypot(*estimate.velocity[:2]) < 0.5
        )
        return Setpoint(hn, he, d, max_speed_xy=config.cruise_speed), (
            "descend" if arrived else "return"
        )
    return Setpoint(hn, he, None, velocity=(0.0, 0.0, descent_speed(config, height))), "descend"


def orbit_setpoint(orbit: Orbit, estimate: Estimate, cruise_speed: float) -> Setpoint:
    """Fly the circle: tangential speed plus a radial correction, limited to cruise speed."""
    p = estimate.position
    dn, de = p[0] - orbit.north, p[1] - orbit.east
    distance = math.hypot(dn, de)
    un, ue = (1.0, 0.0) if distance < 0.1 else (dn / distance, de / distance)
    tn, te = -ue * orbit.direction, un * orbit.direction  # the tangent, in the orbit's sense
    radial = max(-cruise_speed, min(cruise_speed, orbit.radius - distance))
    vn = orbit.speed * tn + radial * un
    ve = orbit.speed * te + radial * ue
    yaw: float | None
    if orbit.yaw_behaviour == 0:
        yaw = math.atan2(-ue, -un)
    elif orbit.yaw_behaviour == 1:
        yaw = orbit.initial_yaw
    elif orbit.yaw_behaviour == 3:
        yaw = math.atan2(te, tn)
    else:
        yaw = None
    return Setpoint(None, None, orbit.down, velocity=(vn, ve, 0.0), yaw=yaw)


def body_to_ned(attitude: tuple[float, float, float, float], v: tuple[float, float, float]):
    """Rotate a body-frame (FRD) vector into NED with the heading only (MAV_FRAME_BODY_NED)."""
    yaw = quat_to_euler(attitude)[2]
    c, s = math.cos(yaw), math.sin(yaw)
    return (c * v[0] - s * v[1], s * v[0] + c * v[1], v[2])
