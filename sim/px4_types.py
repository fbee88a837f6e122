"""The PX4 vocabulary the simulated autopilot speaks: its flight modes and their custom-mode
encoding, the MAVLink result, landed-state and severity values, its parameters
(:class:`AutopilotConfig`, PX4 names and defaults in brackets) and an offboard setpoint.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum, IntEnum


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
    """Autopilot parameters (PX4 parameter names and defaults in brackets).

    Where PX4 SITL was measured (``../shared/docs/px4-sitl.md``, ``docs/sim.md``), the
    defaults reproduce what it did: a take-off to 3 m that hands over to Hold at 2.25 m and
    creeps up from there (7-12 s in all), a landing from 3 m that disarms 11-23 s later, an
    orbit flown slower than asked, and no action of its own when the ground station is lost.
    """

    estimator_ready_s: float = 3.5
    """Simulated seconds after start until the estimator is ready and arming allowed."""
    takeoff_altitude: float = 5.0  # MIS_TAKEOFF_ALT, as measured on PX4 SITL
    takeoff_speed: float = 1.5  # MPC_TKO_SPEED
    spoolup_s: float = 1.0  # COM_SPOOLUP_TIME: motors spin up before a take-off climbs
    takeoff_ramp_s: float = 3.0  # MPC_TKO_RAMP_T: climb speed ramps up over this long
    takeoff_handover: float = 0.75
    """Fraction of the take-off altitude at which Takeoff hands over to Hold (PX4: 2.25 of 3 m)."""
    hold_creep_speed: float = 0.1
    """m/s the rest of the take-off altitude is climbed at in Hold (PX4 crept 2.25 -> 3 m)."""
    land_speed: float = 0.7  # MPC_LAND_SPEED
    land_slow_altitude: float = 5.0  # MPC_LAND_ALT2: below it descend at land_speed
    land_crawl_altitude: float = 1.0  # MPC_LAND_ALT3: below it descend at land_crawl_speed
    land_crawl_speed: float = 0.3  # MPC_LAND_CRWL
    land_detect_s: float = 3.0
    """Seconds of still ground contact before the land detector says landed."""
    descent_speed: float = 1.5  # MPC_Z_VEL_MAX_DN
    cruise_speed: float = 5.0  # MPC_XY_CRUISE
    acceleration_xy: float = 3.0  # MPC_ACC_HOR: the goto and brake trajectory's limit
    jerk_auto: float = 4.0  # MPC_JERK_AUTO: ... and its jerk (sim.trajectory)
    max_speed: float = 12.0  # MPC_XY_VEL_MAX
    rtl_altitude: float = 15.0  # RTL_RETURN_ALT (PX4: 60 m; lower suits a small field)
    disarm_after_land_s: float = 2.0  # COM_DISARM_LAND
    disarm_preflight_s: float = 10.0  # COM_DISARM_PRFLT
    offboard_loss_timeout_s: float = 1.0  # COM_OF_LOSS_T (link seconds)
    offboard_loss_action: str = "hold"  # issue 4; PX4 with no RC lands instead
    gcs_loss_timeout_s: float = 10.0  # COM_DL_LOSS_T (link seconds)
    gcs_loss_action: str = "none"  # NAV_DLL_ACT (PX4 default 0: no action, only a warning)
    failsafe_delay_s: float = 5.0
    """COM_FAIL_ACT_T: a ground-station-loss failsafe first holds this long, then acts (land,
    return); the link coming back meanwhile cancels it. Only that failsafe here (PX4 delays
    the others too)."""
    geofence_radius: float | None = None  # GF_MAX_HOR_DIST, metres from home
    geofence_altitude: float | None = None  # GF_MAX_VER_DIST, metres above home
    geofence_action: str = "hold"  # GF_ACTION
    battery_low: float = 0.15  # BAT_LOW_THR: warn
    battery_critical: float = 0.07  # BAT_CRIT_THR: land
    orbit_default_speed: float = 1.0
    orbit_speed_as_flown: float = 1.0
    """Fraction of the asked orbit speed commanded. PX4 SITL flew 0.6-0.9 m/s when 1 m/s was
    asked on 2 m: with the SIH-like ground damping (sim.physics) the velocity loop alone
    lags that much (0.69 m/s), so nothing is taken off on top any more."""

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
    acceleration: tuple[float, float, float] | None = None
    """An acceleration setpoint (NED, m/s^2) with neither position nor velocity: flown as
    PX4 flies it, without the velocity loop (whose integral PX4 then clears)."""


ACCEPTED = CommandResult(Result.ACCEPTED)
