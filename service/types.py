"""The service's domain types, defined once (style rule 11): what the service asks of the
vehicle (:class:`Intent`), what it knows of it (:class:`DroneState`), what became of each
request (:class:`CommandRecord`), and why the safety gate refused a decision
(:class:`Refusal`) or flew a failsafe (:class:`Failsafe`).

The safety gate, the drone adapter, the REST API and the console all read these; none of
them matches another module's string literals.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum


class Action(StrEnum):
    """The verbs the drone adapter speaks."""

    TAKE_OFF = "take_off"
    LAND = "land"
    HOVER = "hover"
    SUMMON = "summon"
    CIRCLE = "circle"
    STOP = "stop"


class Refusal(StrEnum):
    """Why the safety gate turned a decision down (``docs/safety.md`` has the table)."""

    DISABLED = "disabled"
    NOT_CONTROLLER = "not controller"
    CONTROL_TAKEN = "control taken"
    NO_GESTURE = "no gesture"
    UNKNOWN_BEHAVIOUR = "unknown behaviour"
    DUPLICATE = "duplicate"
    ALREADY_IN_THE_AIR = "already in the air"
    NOT_IN_THE_AIR = "not in the air"
    NO_POSITION = "no position"
    GEOFENCE = "geofence"
    USER_OUTSIDE_GEOFENCE = "user outside geofence"
    HEIGHT = "height"
    TOO_CLOSE_TO_THE_USER = "too close to the user"


class Failsafe(StrEnum):
    """Why the gate hovered on its own."""

    STALLED = "stalled"
    TRACKING_LOST = "tracking lost"


@dataclass(frozen=True)
class Intent:
    """What the service wants the vehicle to do.

    Parameters
    ----------
    action : Action
        What to do (a plain string is converted; an unknown one is a ValueError).
    source : str
        Who asked: a user id, ``"rest"``, ``"zenoh"``, ``"safety"``.
    reason : str
        Free text kept in the command log.
    target_ned : tuple of float, optional
        Summon target, metres (north, east, down) in the field frame (:mod:`service.frames`).
    user_ned : tuple of float, optional
        Where the user stands (field frame), for a summon: its path must keep clear.
    height_m : float, optional
        Take-off height above home (default :attr:`DroneSettings.takeoff_height_m`).
    radius_m : float, optional
        Orbit radius (default :attr:`DroneSettings.orbit_radius_m`).
    """

    action: Action
    source: str
    reason: str = ""
    target_ned: tuple[float, float, float] | None = None
    user_ned: tuple[float, float, float] | None = None
    height_m: float | None = None
    radius_m: float | None = None

    def __post_init__(self) -> None:
        try:
            object.__setattr__(self, "action", Action(self.action))
        except ValueError:
            known = ", ".join(a.value for a in Action)
            raise ValueError(f"unknown action {self.action!r}; expected one of {known}") from None


@dataclass
class DroneState:
    """The vehicle as telemetry last described it.

    Frames (:mod:`service.frames`): ``field_ned`` is the position in the field frame, the one
    every target, the user and the geofence are in; ``position_ned`` is the autopilot's
    local frame (origin where its estimator started; shown, never used to aim);
    ``relative_altitude_m`` is height above home, which PX4 moves at every arming.
    ``updated_monotonic`` is :func:`time.monotonic` at the last telemetry update (0: never).
    """

    connected: bool = False
    armed: bool = False
    in_air: bool = False
    flight_mode: str = "UNKNOWN"
    position_ned: tuple[float, float, float] | None = None
    relative_altitude_m: float | None = None
    latitude_deg: float | None = None
    longitude_deg: float | None = None
    battery_percent: float | None = None
    updated_monotonic: float = 0.0
    velocity_ned: tuple[float, float, float] | None = None
    """Velocity north, east, down (m/s)."""
    health_ok: bool = False
    """MAVSDK's ``health_all_ok``: the autopilot would accept arming."""
    home: tuple[float, float, float] | None = None
    """Home latitude, longitude (degrees) and altitude AMSL (m)."""
    status_text: str = ""
    """The autopilot's last STATUSTEXT (e.g. why it denied a command)."""
    status_text_time: float = 0.0
    """When it came (wall time, :func:`time.time`; 0: never): the console drops old news."""
    field_ned: tuple[float, float, float] | None = None
    """Position north, east, down (m) from the field origin."""
    field_origin: tuple[float, float, float] | None = None
    """The field frame's origin: latitude, longitude (degrees), altitude AMSL (m)."""
    vehicle: str | None = None
    """Which vehicle the link is locked on to: ``"system 1 component 1 at 127.0.0.1:5000
    (signed)"`` (:mod:`service.mavlink_gate`)."""
    refused_messages: int = 0
    """MAVLink messages refused: other systems or addresses, unsigned, impossible jumps."""
    link_loss_failsafe: str = ""
    """What the autopilot does when it loses the service (set at connect), or why not set."""


@dataclass(frozen=True)
class CommandRecord:
    """What became of one intent: ``result`` is ``"ok"``, ``"failed: <why>"``,
    ``"superseded"`` or ``"refused: <why>"``; ``started`` is wall time (:func:`time.time`)
    it started (for a superseded intent: when it was requested)."""

    started: float
    intent: Intent
    result: str
    duration_s: float
