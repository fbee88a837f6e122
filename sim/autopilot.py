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

Two clocks: flight timings (estimator start-up, auto-disarm, land detection) run on
simulated time ``now``; link timings (offboard setpoint loss, ground-station loss) run on
``link_now``, which the UDP runner sets to wall time because the ground station's messages
arrive in wall time whatever the simulation speed.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from enum import Enum, IntEnum

from .control import Estimate, Setpoint
from .physics import quat_to_euler


class FlightMode(Enum):
    """Flight modes with their PX4 ``(main, sub)`` custom-mode encoding."""

    HOLD = (4, 3)
    TAKEOFF = (4, 2)
    LAND = (4, 6)
    RTL = (4, 5)
    OFFBOARD = (6, 0)
    ORBIT = (3, 1)

    @property
    def custom_mode(self) -> int:
        main, sub = self.value
        return (main << 16) | (sub << 24)


class Result(IntEnum):
    """MAV_RESULT values."""

    ACCEPTED = 0
    TEMPORARILY_REJECTED = 1
    DENIED = 2
    UNSUPPORTED = 3
    FAILED = 4
    IN_PROGRESS = 5


class LandedState(IntEnum):
    """MAV_LANDED_STATE values."""

    UNDEFINED = 0
    ON_GROUND = 1
    IN_AIR = 2
    TAKEOFF = 3
    LANDING = 4


class Severity(IntEnum):
    """MAV_SEVERITY values used in STATUSTEXT."""

    EMERGENCY = 0
    ALERT = 1
    CRITICAL = 2
    ERROR = 3
    WARNING = 4
    NOTICE = 5
    INFO = 6


@dataclass(frozen=True)
class CommandResult:
    result: Result
    text: str | None = None
    severity: Severity = Severity.INFO


FAILSAFE_ACTIONS = ("hold", "land", "rtl", "none")


@dataclass(frozen=True)
class AutopilotConfig:
    """Autopilot parameters (PX4 parameter names and defaults in brackets)."""

    estimator_ready_s: float = 3.5
    """Simulated seconds after start until the estimator is ready and arming allowed."""
    takeoff_altitude: float = 5.0  # MIS_TAKEOFF_ALT, as measured on PX4 SITL
    takeoff_speed: float = 1.5  # MPC_TKO_SPEED
    land_speed: float = 0.7  # MPC_LAND_SPEED
    land_slow_altitude: float = 5.0  # MPC_LAND_ALT2: below it descend at land_speed
    descent_speed: float = 1.5  # MPC_Z_VEL_MAX_DN
    cruise_speed: float = 5.0  # MPC_XY_CRUISE
    max_speed: float = 12.0  # MPC_XY_VEL_MAX
    rtl_altitude: float = 15.0  # RTL_RETURN_ALT (PX4: 60 m; lower suits a small field)
    disarm_after_land_s: float = 2.0  # COM_DISARM_LAND
    disarm_preflight_s: float = 10.0  # COM_DISARM_PRFLT
    offboard_loss_timeout_s: float = 1.0  # COM_OF_LOSS_T (link seconds)
    offboard_loss_action: str = "hold"  # issue 4; PX4 with no RC lands instead
    gcs_loss_timeout_s: float = 10.0  # COM_DL_LOSS_T (link seconds)
    gcs_loss_action: str = "rtl"  # NAV_DLL_ACT
    geofence_radius: float | None = None  # GF_MAX_HOR_DIST, metres from home
    geofence_altitude: float | None = None  # GF_MAX_VER_DIST, metres above home
    geofence_action: str = "hold"  # GF_ACTION
    battery_low: float = 0.15  # BAT_LOW_THR: warn
    battery_critical: float = 0.07  # BAT_CRIT_THR: land
    orbit_default_speed: float = 1.0

    def __post_init__(self) -> None:
        for name in ("offboard_loss_action", "gcs_loss_action", "geofence_action"):
            value = getattr(self, name)
            if value not in FAILSAFE_ACTIONS:
                raise ValueError(f"{name} must be one of {FAILSAFE_ACTIONS}, got {value!r}")
        if self.geofence_action not in ("hold", "land"):
            raise ValueError(
                f"geofence_action must be 'hold' or 'land', got {self.geofence_action!r}"
            )


@dataclass
class OffboardSetpoint:
    """An offboard setpoint already resolved into the local NED frame."""

    north: float | None
    east: float | None
    down: float | None
    velocity: tuple[float, float, float]
    yaw: float | None
    yaw_rate: float
    received: float
    """Link time of arrival."""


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
        self.landed = True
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
        self._orbit: dict[str, float] = {}
        self._offboard: OffboardSetpoint | None = None
        self._armed_at = 0.0
        self._flew_since_arming = False
        self._landed_at = 0.0
        self._contact_since: float | None = None
        self._gcs_last: float | None = None
        self._gcs_lost = False
        self._fence_breached = False
        self._battery_warned = False
        self._battery_landing = False

    # -- status ------------------------------------------------------------------------------

    def say(self, text: str, severity: Severity = Severity.INFO) -> None:
        """Queue a STATUSTEXT for the ground station."""
        self.messages.append((severity, text))

    @property
    def ready(self) -> bool:
        """The estimator has converged: health is good and arming is possible."""
        return self.now >= self.config.estimator_ready_s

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

    def _brake_point(self) -> tuple[float, float, float]:
        """Where the vehicle comes to rest if it brakes now (hold target)."""
        p = self.estimate.position
        v = self.estimate.velocity
        a = 3.0  # MPC_ACC_HOR
        speed = math.hypot(v[0], v[1])
        reach = speed / (2 * a)
        return (p[0] + v[0] * reach, p[1] + v[1] * reach, p[2])

    def _set_mode(self, mode: FlightMode) -> None:
        if mode is not self.mode:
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
        self._flew_since_arming = False
        self._battery_landing = False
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
        self.failsafe = False
        self._enter_hold()
        return ACCEPTED

    def _enter_hold(self) -> None:
        self._target = self._brake_point()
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
        if not self._inside_fence(north, east, down):
            return self._denied("Reposition denied: target outside the geofence")
        self.failsafe = False
        self._target = (north, east, down)
        self._target_speed = (
            min(speed, self.config.max_speed)
            if speed is not None and math.isfinite(speed) and speed > 0
            else self.config.cruise_speed
        )
        self._target_yaw = yaw if yaw is not None and math.isfinite(yaw) else None
        self._set_mode(FlightMode.HOLD)
        return ACCEPTED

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
        self.failsafe = False
        self._orbit = {
            "north": centre[0],
            "east": centre[1],
            "down": down,
            "radius": abs(radius),
            "speed": speed,
            "direction": direction,
            "yaw_behaviour": float(yaw_behaviour),
            "initial_yaw": quat_to_euler(self.estimate.attitude)[2],
        }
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

    def set_home(self, north: float, east: float, down: float) -> CommandResult:
        self.home = (north, east, down)
        self.say("Home position updated")
        return ACCEPTED

    def gcs_heartbeat(self) -> None:
        """A HEARTBEAT from a ground station arrived (at :attr:`link_now`)."""
        self._gcs_last = self.link_now
        if self._gcs_lost:
            self._gcs_lost = False
            self.say("GCS connection regained")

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
        self._land_detector(on_ground, height_true)
        self._failsafes()
        if not self.armed:
            self.motors = "off"
            return None
        if self.landed:
            # Auto-disarm: after a landing, and when armed but never taken off.
            if self._flew_since_arming and now - self._landed_at > self.config.disarm_after_land_s:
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

    def _land_detector(self, on_ground: bool, height_true: float) -> None:
        if self.landed:
            if not on_ground and height_true > 0.15:
                self.landed = False
                self._contact_since = None
                if self.armed:
                    self._flew_since_arming = True
                    self.say("Takeoff detected")
            return
        if on_ground:
            if self._contact_since is None:
                self._contact_since = self.now
            vd = self.estimate.velocity[2]
            if self.now - self._contact_since > 0.5 and abs(vd) < 0.5:
                self.landed = True
                self._landed_at = self.now
                self.say("Landing detected")
                if self.mode in (FlightMode.TAKEOFF, FlightMode.ORBIT, FlightMode.OFFBOARD):
                    self._set_mode(FlightMode.LAND)
        else:
            self._contact_since = None

    def _failsafes(self) -> None:
        c = self.config
        # Ground-station link.
        if self._gcs_last is not None and not self._gcs_lost:
            if self.link_now - self._gcs_last > c.gcs_loss_timeout_s:
                self._gcs_lost = True
                self.say("Connection to ground station lost", Severity.CRITICAL)
                if self._flying() and c.gcs_loss_action != "none":
                    self._failsafe_action(c.gcs_loss_action, "no connection to ground station")
        if not self._flying():
            return
        # Offboard setpoints.
        if self.mode is FlightMode.OFFBOARD:
            last = self._offboard.received if self._offboard is not None else -math.inf
            if self.link_now - last > c.offboard_loss_timeout_s:
                self._failsafe_action(c.offboard_loss_action, "offboard setpoints lost")
        # Geofence.
        p = self.estimate.position
        inside = self._inside_fence(p[0], p[1], p[2])
        if not inside and not self._fence_breached:
            self._fence_breached = True
            self.say("Geofence breached", Severity.CRITICAL)
            self._failsafe_action(c.geofence_action, "geofence breached")
        elif inside:
            self._fence_breached = False
        # Battery.
        if self.battery < c.battery_low and not self._battery_warned:
            self._battery_warned = True
            self.say("Low battery level! Return advised", Severity.WARNING)
        if self.battery < c.battery_critical and not self._battery_landing:
            self._battery_landing = True
            self.say("Critical battery level! Landing", Severity.CRITICAL)
            self.failsafe = True
            if self.mode is not FlightMode.LAND:
                self._start_land()

    def _failsafe_action(self, action: str, why: str) -> None:
        self.failsafe = True
        if action == "none":
            self.say(f"Failsafe warning: {why}", Severity.WARNING)
            return
        self.say(f"Failsafe activated: {why}, {action}", Severity.CRITICAL)
        if action == "hold":
            self._enter_hold()
        elif action == "land":
            if self.mode is not FlightMode.LAND:
                self._start_land()
        elif action == "rtl":
            self._start_rtl()

    def _inside_fence(self, north: float, east: float, down: float) -> bool:
        c = self.config
        h = self.home
        if (
            c.geofence_radius is not None
            and math.hypot(north - h[0], east - h[1]) > c.geofence_radius
        ):
            return False
        return not (c.geofence_altitude is not None and h[2] - down > c.geofence_altitude)

    # -- per-mode setpoints --------------------------------------------------------------------

    def _descent_speed(self) -> float:
        c = self.config
        return c.land_speed if self.height < c.land_slow_altitude else c.descent_speed

    def _mode_setpoint(self) -> Setpoint | None:
        c = self.config
        p = self.estimate.position
        mode = self.mode
        if mode is FlightMode.HOLD:
            n, e, d = self._target
            return Setpoint(n, e, d, yaw=self._target_yaw, max_speed_xy=self._target_speed)
        if mode is FlightMode.TAKEOFF:
            n, e, d = self._target
            if abs(p[2] - d) < 0.15 and abs(self.estimate.velocity[2]) < 0.3:
                self._target = (n, e, d)
                self._set_mode(FlightMode.HOLD)
                self._target_speed = c.cruise_speed
                self._target_yaw = None
            return Setpoint(n, e, d, max_speed_up=c.takeoff_speed, max_speed_xy=1.0)
        if mode is FlightMode.LAND:
            n, e, _ = self._target
            return Setpoint(n, e, None, velocity=(0.0, 0.0, self._descent_speed()))
        if mode is FlightMode.RTL:
            return self._rtl_setpoint()
        if mode is FlightMode.ORBIT:
            return self._orbit_setpoint()
        if mode is FlightMode.OFFBOARD:
            s = self._offboard
            if s is None:  # cannot happen: start_offboard requires a setpoint
                return Setpoint(p[0], p[1], p[2])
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

    def _rtl_setpoint(self) -> Setpoint:
        c = self.config
        p = self.estimate.position
        hn, he, _ = self.home
        n, e, d = self._target
        if self._rtl_phase == "climb":
            if p[2] - d < 0.3:
                self._rtl_phase = "return"
            return Setpoint(n, e, d)
        if self._rtl_phase == "return":
            if (
                math.hypot(p[0] - hn, p[1] - he) < 0.5
                and math.hypot(*self.estimate.velocity[:2]) < 0.5
            ):
                self._rtl_phase = "descend"
            return Setpoint(hn, he, d, max_speed_xy=c.cruise_speed)
        return Setpoint(hn, he, None, velocity=(0.0, 0.0, self._descent_speed()))

    def _orbit_setpoint(self) -> Setpoint:
        o = self._orbit
        p = self.estimate.position
        dn, de = p[0] - o["north"], p[1] - o["east"]
        distance = math.hypot(dn, de)
        if distance < 0.1:
            un, ue = 1.0, 0.0
        else:
            un, ue = dn / distance, de / distance
        # Tangent, clockwise seen from above for direction +1: north -> east.
        tn, te = -ue * o["direction"], un * o["direction"]
        radial = max(
            -self.config.cruise_speed, min(self.config.cruise_speed, o["radius"] - distance)
        )
        speed = o["speed"]
        # Centripetal feed-forward is the controller's slew of this rotating setpoint.
        vn = speed * tn + radial * un
        ve = speed * te + radial * ue
        behaviour = int(o["yaw_behaviour"])
        if behaviour == 0:
            yaw: float | None = math.atan2(-ue, -un)
        elif behaviour == 1:
            yaw = o["initial_yaw"]
        elif behaviour == 3:
            yaw = math.atan2(te, tn)
        else:
            yaw = None
        return Setpoint(None, None, o["down"], velocity=(vn, ve, 0.0), yaw=yaw)

    def orbit_status(self) -> dict[str, float] | None:
        """Centre, radius and direction of the current orbit (``None`` if not orbiting)."""
        return dict(self._orbit) if self.mode is FlightMode.ORBIT else None


def body_to_ned(attitude: tuple[float, float, float, float], v: tuple[float, float, float]):
    """Rotate a body-frame (FRD) vector into NED with the heading only (MAV_FRAME_BODY_NED)."""
    yaw = quat_to_euler(attitude)[2]
    c, s = math.cos(yaw), math.sin(yaw)
    return (c * v[0] - s * v[1], s * v[0] + c * v[1], v[2])


__all__ = [
    "Autopilot",
    "AutopilotConfig",
    "CommandResult",
    "FlightMode",
    "LandedState",
    "OffboardSetpoint",
    "Result",
    "Severity",
    "body_to_ned",
]
