"""The autopilot: flight modes, commands, land detector and failsafes, PX4-like.

This module decides *what* the vehicle should do; :mod:`sim.control` decides how. It knows
nothing of sockets or MAVLink encoding: the link (:mod:`sim.mavlink_link`) turns MAVLink
commands into calls such as :meth:`Autopilot.arm` and sends back the :class:`CommandResult`
(a MAV_RESULT value and an optional STATUSTEXT) and the queued :attr:`Autopilot.messages`.

Modes and their PX4 encoding (``custom_mode = main << 16 | sub << 24``):

========  ==========  =========================================================
mode      main / sub  behaviour
========  ==========  =========================================================
HOLD      4 / 3       hold position (also the goto / DO_REPOSITION target)
TAKEOFF   4 / 2       climb to the takeoff altitude, then HOLD
LAND      4 / 6       descend at the land speed, disarm 2 s after touchdown
RTL       4 / 5       climb to the return altitude, fly home, land
OFFBOARD  6 / 0       follow SET_POSITION_TARGET_LOCAL_NED setpoints
ORBIT     3 / 1       circle a centre (MAV_CMD_DO_ORBIT); MAVSDK reports POSCTL
========  ==========  =========================================================

This module is the mode machine only, and over 400 lines for a reason: every command and
transition reads and writes the same few fields (mode, armed, targets), so they stay in one
class. The setpoint each mode flies is :mod:`sim.setpoints`, the land detector and
failsafes are :mod:`sim.failsafes`, the PX4 vocabulary is :mod:`sim.px4_types`.

Two clocks: flight timings (estimator start-up, auto-disarm, land detection) run on
simulated time ``now``; link timings (offboard setpoint loss, ground-station loss) run on
``link_now``, which the UDP runner sets to wall time because the ground station's messages
arrive in wall time whatever the simulation speed.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import replace

from .control import Estimate, Setpoint
from .failsafes import FailsafeAction, FailsafeMonitor, LandDetector, inside_fence
from .physics import quat_to_euler
from .px4_types import (
    AutopilotConfig,
    CommandResult,
    FlightMode,
    LandedState,
    OffboardSetpoint,
    Result,
    Severity,
)
from .setpoints import Orbit, brake_point, descent_speed, orbit_setpoint, rtl_setpoint
from .trajectory import GotoTrajectory

ACCEPTED = CommandResult(Result.ACCEPTED)


class Autopilot:
    """Mode logic, commands and failsafes for one vehicle.

    Parameters
    ----------
    config : AutopilotConfig

    Notes
    -----
    Call :meth:`update` once per control step with the current estimate; it returns the
    :class:`Setpoint` to fly, or ``None`` with :attr:`motors` ``"off"`` / ``"idle"``.
    """

    def __init__(self, config: AutopilotConfig | None = None):
        self.config = config if config is not None else AutopilotConfig()
        self.mode = FlightMode.HOLD
        self.armed = False
        self.terminated = False
        self.motors = "off"
        self.failsafe = False
        self.messages: deque[tuple[Severity, str]] = deque(maxlen=64)
        self.now = 0.0
        self.link_now = 0.0
        self.estimate = Estimate((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (1.0, 0, 0, 0), (0, 0, 0))
        self.home = (0.0, 0.0, 0.0)
        self.on_ground = True
        self.battery = 1.0
        self._target = (0.0, 0.0, 0.0)  # HOLD / TAKEOFF / LAND target (NED)
        self._target_speed = self.config.cruise_speed
        self._target_yaw: float | None = None
        self._rtl_phase = "climb"
        self._orbit: Orbit | None = None
        self._offboard: OffboardSetpoint | None = None
        self._armed_at = 0.0
        self._climb_from = 0.0  # a take-off climbs from then on (motors spun up)
        self._creep = False  # in Hold, the rest of a take-off is climbed slowly
        self._flew_since_arming = False
        self._land_detector = LandDetector(self.config.land_detect_s)
        self._trajectory = GotoTrajectory()
        self._stepped_at: float | None = None  # when the trajectory last stepped (sim time)
        self._failsafes = FailsafeMonitor(self.say)
        self._delayed: tuple[FailsafeAction, float] | None = None  # (action, when, link time)

    # -- status ------------------------------------------------------------------------------

    def say(self, text: str, severity: Severity = Severity.INFO) -> None:
        """Queue a STATUSTEXT for the ground station."""
        self.messages.append((severity, text))

    @property
    def ready(self) -> bool:
        """The estimator has converged: health is good and arming is possible."""
        return self.now >= self.config.estimator_ready_s

    @property
    def gcs_lost(self) -> bool:
        """No ground-station heartbeat for ``gcs_loss_timeout_s`` (after one was heard)."""
        return self._failsafes.gcs_lost

    @property
    def landed(self) -> bool:
        """The land detector's verdict: on the ground."""
        return self._land_detector.landed

    @property
    def landed_state(self) -> LandedState:
        if self.landed:
            return LandedState.ON_GROUND
        if self.mode is FlightMode.TAKEOFF:
            return LandedState.TAKEOFF
        if self.mode is FlightMode.LAND or (
            self.mode is FlightMode.RTL and self._rtl_phase == "descend"
        ):
            return LandedState.LANDING
        return LandedState.IN_AIR

    @property
    def height(self) -> float:
        """Estimated metres above home."""
        return self.home[2] - self.estimate.position[2]

    def _denied(self, text: str) -> CommandResult:
        self.say(text, Severity.CRITICAL)
        return CommandResult(Result.DENIED, text, Severity.CRITICAL)

    def _flying(self) -> bool:
        return self.armed and not self.landed

    def _set_mode(self, mode: FlightMode) -> None:
        if mode is not self.mode:
            if mode is FlightMode.HOLD:  # PX4 starts Hold's trajectory from the vehicle
                p, v = self.estimate.position, self.estimate.velocity
                self._trajectory.reset((p[0], p[1]), (v[0], v[1]))
                self._stepped_at = None
            self.mode = mode

    # -- commands ----------------------------------------------------------------------------

    def arm(self, force: bool = False) -> CommandResult:
        if self.armed:
            return ACCEPTED
        if self.terminated:
            return self._denied("Arming denied: flight termination active, reboot required")
        if not force:
            if not self.ready:
                return self._denied("Arming denied: Resolve system health failures first")
            if self.battery < self.config.battery_critical:
                return self._denied("Arming denied: battery critically low")
            if not self.landed:
                return self._denied("Arming denied: vehicle not landed")
        self.armed = True
        self._armed_at = self.now
        self._climb_from = max(self._climb_from, self.now + self.config.spoolup_s)
        self._flew_since_arming = False
        self._failsafes.armed()
        self.home = self.estimate.position  # PX4 sets home at arming
        if self.mode is not FlightMode.TAKEOFF:
            self._set_mode(FlightMode.HOLD)
            self._target = self.estimate.position
        self.say("Armed by external command")
        return ACCEPTED

    def disarm(self, force: bool = False) -> CommandResult:
        if not self.armed:
            return ACCEPTED
        if not self.landed and not force:
            return self._denied("Disarming denied: not landed")
        self._disarm("Disarmed by external command" if self.landed else "Killed: motors off")
        return ACCEPTED

    def _disarm(self, text: str) -> None:
        self.armed = False
        self.failsafe = False
        self._set_mode(FlightMode.HOLD)
        self._target = self.estimate.position
        self.say(text)

    def terminate(self) -> CommandResult:
        """Flight termination: motors off now; a reboot (restart) is needed to fly again."""
        self.terminated = True
        if self.armed:
            self._disarm("Flight termination active")
        else:
            self.say("Flight termination active", Severity.CRITICAL)
        return ACCEPTED

    def takeoff(self, altitude: float | None = None) -> CommandResult:
        """Climb to ``altitude`` metres above home (default :attr:`takeoff_altitude`)."""
        if not self.ready:
            return self._denied("Takeoff denied: no valid position estimate yet")
        if self.terminated:
            return self._denied("Takeoff denied: flight termination active")
        if altitude is None or not math.isfinite(altitude):
            altitude = self.config.takeoff_altitude
            self.say(f"Using default takeoff altitude: {altitude:.1f} m")
        if altitude < 0.5:
            return self._denied(f"Takeoff denied: altitude {altitude:.1f} m is too low")
        p = self.estimate.position
        self._target = (p[0], p[1], self.home[2] - altitude)
        self._target_yaw = None
        self.failsafe = False
        self._climb_from = self.now + self.config.spoolup_s
        self._set_mode(FlightMode.TAKEOFF)
        return ACCEPTED

    def land(self) -> CommandResult:
        if not self.armed:
            return self._denied("Land denied: not armed")
        self._start_land()
        return ACCEPTED

    def _start_land(self) -> None:
        p = self.estimate.position
        self._target = (p[0], p[1], p[2])
        self._set_mode(FlightMode.LAND)
        if not self.landed:
            self.say("Landing at current position")

    def hold(self) -> CommandResult:
        """Switch to Hold: brake and hold where the vehicle comes to rest.

        As on PX4, a switch to the mode the vehicle is already in does nothing: a goto
        (DO_REPOSITION) runs inside Hold, so Hold does not stop it. To stop a goto, send a
        reposition to where the vehicle is.
        """
        if self.mode is FlightMode.HOLD:
            return ACCEPTED
        self.failsafe = False
        self._enter_hold()
        return ACCEPTED

    def _enter_hold(self) -> None:
        self._creep = False
        self._target = brake_point(self.estimate, self.config)
        self._target_speed = self.config.cruise_speed
        self._target_yaw = None
        self._set_mode(FlightMode.HOLD)

    def return_to_launch(self) -> CommandResult:
        if not self._flying():
            return self._denied("Return denied: not flying")
        self.failsafe = False
        self._start_rtl()
        return ACCEPTED

    def _start_rtl(self) -> None:
        p = self.estimate.position
        near_home = math.hypot(p[0] - self.home[0], p[1] - self.home[1]) < 2.0
        self._rtl_phase = "descend" if near_home else "climb"
        altitude = max(self.height, self.config.rtl_altitude)
        self._target = (p[0], p[1], self.home[2] - altitude)
        self._set_mode(FlightMode.RTL)
        self.say("Returning to launch")

    def reposition(
        self,
        north: float,
        east: float,
        down: float | None = None,
        speed: float | None = None,
        yaw: float | None = None,
    ) -> CommandResult:
        """Goto (MAV_CMD_DO_REPOSITION): fly to a local NED point and hold there."""
        if not self._flying():
            return self._denied("Reposition denied: not flying")
        if down is None or not math.isfinite(down):
            down = self.estimate.position[2]
        if not inside_fence(self.config, self.home, north, east, down):
            return self._denied("Reposition denied: target outside the geofence")
        self.failsafe = False
        self._target = (north, east, down)
        self._target_speed = (
            min(speed, self.config.max_speed)
            if speed is not None and math.isfinite(speed) and speed > 0
            else self.config.cruise_speed
        )
        self._target_yaw = yaw if yaw is not None and math.isfinite(yaw) else None
        self._creep = False
        self._set_mode(FlightMode.HOLD)
        return ACCEPTED

    def pause(self) -> CommandResult:
        """DO_REPOSITION with no position, altitude or yaw (all NaN): PX4 pauses, braking to
        where it can stop (its Hold entry point, :func:`sim.setpoints.brake_point`)."""
        north, east, down = brake_point(self.estimate, self.config)
        return self.reposition(north, east, down)

    def set_speed(self, speed: float) -> CommandResult:
        """MAV_CMD_DO_CHANGE_SPEED: the speed of the current and later gotos."""
        if not math.isfinite(speed) or speed <= 0:
            return self._denied(f"Speed change denied: {speed} m/s")
        self._target_speed = min(speed, self.config.max_speed)
        return ACCEPTED

    def orbit(
        self,
        radius: float,
        speed: float | None = None,
        yaw_behaviour: int = 0,
        centre: tuple[float, float] | None = None,
        down: float | None = None,
    ) -> CommandResult:
        """Circle ``centre`` (default: here); positive radius clockwise seen from above."""
        if not self._flying():
            return self._denied("Orbit denied: not flying")
        if not math.isfinite(radius) or not 1.0 <= abs(radius) <= 1000.0:
            return self._denied(f"Orbit denied: radius {radius} m out of range (1..1000)")
        p = self.estimate.position
        if centre is None or not all(math.isfinite(c) for c in centre):
            centre = (p[0], p[1])
        if down is None or not math.isfinite(down):
            down = p[2]
        if speed is None or not math.isfinite(speed) or speed == 0:
            speed = self.config.orbit_default_speed
        direction = math.copysign(1.0, radius) * math.copysign(1.0, speed)
        # Keep the centripetal acceleration within what the controller can do (~2 m/s^2).
        speed = min(abs(speed), math.sqrt(2.0 * abs(radius)), self.config.max_speed)
        speed *= self.config.orbit_speed_as_flown
        self.failsafe = False
        self._orbit = Orbit(
            north=centre[0],
            east=centre[1],
            down=down,
            radius=abs(radius),
            speed=speed,
            direction=direction,
            yaw_behaviour=int(yaw_behaviour),
            initial_yaw=quat_to_euler(self.estimate.attitude)[2],
        )
        self._set_mode(FlightMode.ORBIT)
        return ACCEPTED

    def set_px4_mode(self, main: int, sub: int) -> CommandResult:
        """MAV_CMD_DO_SET_MODE with a PX4 custom mode."""
        if (main, sub) == FlightMode.HOLD.value:
            return self.hold()
        if (main, sub) == FlightMode.TAKEOFF.value:
            return self.takeoff(None)
        if (main, sub) == FlightMode.LAND.value:
            return self.land()
        if (main, sub) == FlightMode.RTL.value:
            return self.return_to_launch()
        if main == 6:
            return self.start_offboard()
        if main == 4 and sub == 4:
            return self._denied("Mission denied: no mission uploaded")
        if main in (1, 2, 3, 5, 7, 8):
            return self._denied("Mode denied: no manual control input (RC) in the simulator")
        text = f"Mode {main}/{sub} is not supported by the simulator"
        self.say(text, Severity.WARNING)
        return CommandResult(Result.UNSUPPORTED, text, Severity.WARNING)

    def start_offboard(self) -> CommandResult:
        recent = (
            self._offboard is not None
            and self.link_now - self._offboard.received < self.config.offboard_loss_timeout_s
        )
        if not recent:
            return self._denied("Offboard denied: no recent setpoints")
        if not self.armed:
            return self._denied("Offboard denied: not armed")
        self.failsafe = False
        self._set_mode(FlightMode.OFFBOARD)
        return ACCEPTED

    def offboard_setpoint(self, setpoint: OffboardSetpoint) -> None:
        """A SET_POSITION_TARGET_* arrived (any mode: setpoints come before the switch)."""
        self._offboard = setpoint

    def place_in_air(self) -> None:
        """Armed, flying, holding here: a scenario that starts in the air (see
        :meth:`sim.vehicle.SimulatedVehicle.place_in_air`)."""
        self.armed = True
        self._flew_since_arming = True
        self._land_detector.airborne()
        self._enter_hold()
        p = self.estimate.position
        self._trajectory.reset((p[0], p[1]), (0.0, 0.0))

    def set_home(self, north: float, east: float, down: float) -> CommandResult:
        self.home = (north, east, down)
        self.say("Home position updated")
        return ACCEPTED

    def gcs_heartbeat(self) -> None:
        """A HEARTBEAT from a ground station arrived (at :attr:`link_now`)."""
        self._failsafes.gcs_heartbeat(self.link_now)

    # -- the control-rate step ----------------------------------------------------------------

    def update(
        self,
        now: float,
        link_now: float,
        estimate: Estimate,
        on_ground: bool,
        battery: float,
        height_true: float,
    ) -> Setpoint | None:
        """Advance mode logic; return the setpoint to fly (``None``: motors per :attr:`motors`).

        Parameters
        ----------
        now, link_now : float
            Simulated and link time, seconds.
        estimate : Estimate
        on_ground : bool
            The airframe is resting on the ground (contact switch / land detector input).
        battery : float
            State of charge 0..1.
        height_true : float
            True height above ground, for the land detector's "lifted off" test.
        """
        self.now = now
        self.link_now = link_now
        self.estimate = estimate
        self.on_ground = on_ground
        self.battery = battery
        if not self.armed:  # PX4: home follows the vehicle while it is disarmed
            self.home = estimate.position
        self._detect_landing(on_ground, height_true)
        offboard_since = None
        if self.mode is FlightMode.OFFBOARD:
            offboard_since = self._offboard.received if self._offboard is not None else -math.inf
        for failsafe in self._failsafes.check(
            self.config,
            link_now,
            self._flying(),
            offboard_since,
            estimate.position,
            self.home,
            battery,
        ):
            self._failsafe_action(failsafe)
        self._delayed_failsafe()
        if not self.armed:
            self.motors = "off"
            return None
        if self.landed:
            # Auto-disarm: after a landing, and when armed but never taken off.
            landed_at = self._land_detector.landed_at
            if self._flew_since_arming and now - landed_at > self.config.disarm_after_land_s:
                self._disarm("Disarmed by landing")
                self.motors = "off"
                return None
            if (
                not self._flew_since_arming
                and now - self._armed_at > self.config.disarm_preflight_s
            ):
                self._disarm("Disarmed by auto preflight disarming")
                self.motors = "off"
                return None
        setpoint = self._mode_setpoint()
        if self.landed and not self._wants_to_climb(setpoint):
            self.motors = "idle"
            return None
        self.motors = "fly"
        return setpoint

    def _wants_to_climb(self, setpoint: Setpoint | None) -> bool:
        if setpoint is None or self.mode in (FlightMode.LAND, FlightMode.RTL):
            return False
        ground = self.estimate.position[2]
        if setpoint.down is not None:
            return setpoint.down < ground - 0.3
        return setpoint.velocity[2] < -0.2

    def _detect_landing(self, on_ground: bool, height_true: float) -> None:
        event = self._land_detector.update(
            self.now, on_ground, height_true, self.estimate.velocity[2]
        )
        if event == "takeoff" and self.armed:
            self._flew_since_arming = True
            self.say("Takeoff detected")
        elif event == "landing":
            self.say("Landing detected")
            if self.mode in (FlightMode.TAKEOFF, FlightMode.ORBIT, FlightMode.OFFBOARD):
                self._set_mode(FlightMode.LAND)

    def _failsafe_action(self, failsafe: FailsafeAction) -> None:
        self.failsafe = True
        action, why = failsafe.action, failsafe.why
        if action == "none":
            self.say(f"Failsafe warning: {why}", Severity.WARNING)
            return
        if failsafe.delayed and self.mode is FlightMode.LAND:
            return  # PX4 ignores the ground station's loss while landing
        delay = self.config.failsafe_delay_s
        if failsafe.delayed and action in ("land", "rtl") and delay > 0:
            # PX4 (COM_FAIL_ACT_T): Hold first, the action after the delay
            self.say(
                f"Failsafe activated: entering Hold for {delay:.0f} seconds", Severity.CRITICAL
            )
            if self.mode is not FlightMode.HOLD:  # as on PX4: a goto already in Hold goes on
                self._enter_hold()
            self._delayed = (replace(failsafe, delayed=False), self.link_now + delay)
            return
        if failsafe.announce:
            self.say(f"Failsafe activated: {why}, {action}", Severity.CRITICAL)
        if action == "hold":
            self._enter_hold()
        elif action == "land":
            if self.mode is not FlightMode.LAND:
                self._start_land()
        elif action == "rtl":
            self._start_rtl()

    def _delayed_failsafe(self) -> None:
        """Carry out a delayed failsafe when its time comes; drop it if the ground station
        came back first (the vehicle stays in Hold)."""
        if self._delayed is None:
            return
        failsafe, when = self._delayed
        if not self._failsafes.gcs_lost or not self.armed:
            self._delayed = None
        elif self.link_now >= when:
            self._delayed = None
            self._failsafe_action(failsafe)

    # -- per-mode setpoints --------------------------------------------------------------------

    def _mode_setpoint(self) -> Setpoint | None:
        c = self.config
        p = self.estimate.position
        mode = self.mode
        if mode is FlightMode.HOLD:
            n, e, d = self._target
            climb = c.hold_creep_speed if self._creep else Setpoint.max_speed_up
            self._creep = self._creep and abs(p[2] - d) > 0.05
            trajectory, v = self._trajectory, self.estimate.velocity
            # The trajectory moves on only while Hold runs (at most one control step at a time).
            dt = (
                0.0 if self._stepped_at is None else min(0.1, max(0.0, self.now - self._stepped_at))
            )
            self._stepped_at = self.now
            if self.landed:  # on the ground the trajectory stays with the vehicle
                trajectory.reset((p[0], p[1]), (v[0], v[1]))
            else:  # a goto or a brake: PX4's jerk-limited trajectory (sim.trajectory)
                trajectory.step((n, e), self._target_speed, c.acceleration_xy, c.jerk_auto, dt)
            (tn, te), (tvn, tve) = trajectory.position, trajectory.velocity
            return Setpoint(
                tn,
                te,
                d,
                velocity=(tvn, tve, 0.0),
                yaw=self._target_yaw,
                max_speed_xy=c.max_speed,
                max_speed_up=climb,
            )
        if mode is FlightMode.TAKEOFF:
            n, e, d = self._target
            if self.now < self._climb_from:  # motors spinning up: stay on the ground
                return Setpoint(n, e, p[2], max_speed_xy=1.0)
            if self.home[2] - p[2] >= c.takeoff_handover * (self.home[2] - d):
                # PX4 hands over to Hold short of the altitude, which then creeps up to it.
                self._set_mode(FlightMode.HOLD)
                self._creep = True
                self._target_speed = c.cruise_speed
                self._target_yaw = None
            ramp = min(1.0, max(0.05, (self.now - self._climb_from) / c.takeoff_ramp_s))
            return Setpoint(n, e, d, max_speed_up=c.takeoff_speed * ramp, max_speed_xy=1.0)
        if mode is FlightMode.LAND:
            n, e, _ = self._target
            return Setpoint(n, e, None, velocity=(0.0, 0.0, descent_speed(c, self.height)))
        if mode is FlightMode.RTL:
            setpoint, self._rtl_phase = rtl_setpoint(
                self._rtl_phase, self._target, self.home, self.estimate, c, self.height
            )
            return setpoint
        if mode is FlightMode.ORBIT and self._orbit is not None:
            return orbit_setpoint(self._orbit, self.estimate, c.cruise_speed)
        if mode is FlightMode.OFFBOARD:
            s = self._offboard
            if s is None:  # cannot happen: start_offboard requires a setpoint
                return Setpoint(p[0], p[1], p[2])
            if s.acceleration is not None:
                return Setpoint(acceleration=s.acceleration, yaw=s.yaw, yaw_rate=s.yaw_rate)
            return Setpoint(
                s.north,
                s.east,
                s.down,
                velocity=s.velocity,
                yaw=s.yaw,
                yaw_rate=s.yaw_rate,
                max_speed_xy=c.max_speed,
            )
        return None

    def orbit_status(self) -> Orbit | None:
        """The orbit being flown (``None`` if not orbiting)."""
        return self._orbit if self.mode is FlightMode.ORBIT else None


__all__ = ["ACCEPTED", "Autopilot"]
