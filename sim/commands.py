"""What the simulated vehicle does with what it receives: commands, setpoints, parameters
and mission requests, each answered as PX4 answers them.

Everything that comes in is untrusted: a handler that cannot use a message's fields raises
and the link drops the message (counted); a command it cannot carry out is answered
``DENIED`` with a STATUSTEXT saying why, and an unknown one ``UNSUPPORTED``.

Every field is checked against a range before it reaches the autopilot (:class:`Limits`):
latitudes and longitudes on the globe and within :attr:`Limits.range_m` of the origin (the
simulator's earth is flat around its origin), altitudes, speeds, yaws, setpoints, the
arm/disarm flag and each parameter's own range. A DO_ORBIT at latitude 300 was accepted and
then killed the simulator's loop: its orbit status did not fit MAVLink's int32 latitude.
"""

from __future__ import annotations

import math
import struct
import time
from dataclasses import replace
from typing import TYPE_CHECKING, Any

from pymavlink.dialects.v20 import common as mavlink

from .px4_types import OffboardSetpoint, Result, Severity
from .setpoints import body_to_ned

if TYPE_CHECKING:
    from .mavlink_link import MavlinkLink

INT32_MAX = 2**31 - 1
FORCE_MAGIC = 21196  # MAV_CMD_COMPONENT_ARM_DISARM param2: force / kill

# Parameters a ground station may read and set: PX4 name -> (AutopilotConfig field, range).
# REAL32 unless named in INT_PARAMETERS (PX4's INT32 ones, sent "bytewise" as PX4 does: the
# int's four bytes in the float field).
PARAMETERS: dict[str, tuple[str, tuple[float, float]]] = {
    "MIS_TAKEOFF_ALT": ("takeoff_altitude", (0.0, 500.0)),
    "MPC_TKO_SPEED": ("takeoff_speed", (0.1, 10.0)),
    "MPC_LAND_SPEED": ("land_speed", (0.1, 10.0)),
    "MPC_XY_CRUISE": ("cruise_speed", (0.1, 30.0)),
    "MPC_ACC_HOR": ("acceleration_xy", (0.5, 15.0)),
    "MPC_JERK_AUTO": ("jerk_auto", (1.0, 80.0)),
    "RTL_RETURN_ALT": ("rtl_altitude", (0.0, 1000.0)),
    "COM_DISARM_LAND": ("disarm_after_land_s", (-1.0, 60.0)),
    "COM_DISARM_PRFLT": ("disarm_preflight_s", (-1.0, 600.0)),
    "COM_OF_LOSS_T": ("offboard_loss_timeout_s", (0.0, 60.0)),
    "COM_DL_LOSS_T": ("gcs_loss_timeout_s", (1.0, 300.0)),
    "NAV_DLL_ACT": ("gcs_loss_action", (0.0, 3.0)),
    "COM_FAIL_ACT_T": ("failsafe_delay_s", (0.0, 25.0)),
    "BAT_LOW_THR": ("battery_low", (0.0, 1.0)),
    "BAT_CRIT_THR": ("battery_critical", (0.0, 1.0)),
}


INT_PARAMETERS = {"COM_DL_LOSS_T", "NAV_DLL_ACT"}
NAV_DLL_ACT = {0: "none", 1: "hold", 2: "rtl", 3: "land"}
"""PX4's NAV_DLL_ACT values the simulator carries out (5 terminate, 6 disarm are not)."""


def _int_of(value: float) -> int:
    """An INT32 parameter's value from PX4's bytewise float encoding."""
    return struct.unpack("<i", struct.pack("<f", value))[0]


def _bytewise(value: int) -> float:
    return struct.unpack("<f", struct.pack("<i", value))[0]


class Limits:
    """The ranges every command and setpoint field is checked against (class constants)."""

    range_m = 50_000.0  # farthest target from the origin (flat earth beyond that is wrong)
    altitude_m = (-500.0, 10_000.0)  # AMSL
    speed_m_s = 100.0
    acceleration_m_s2 = 50.0
    yaw_deg = 360.0
    yaw_rate_rad_s = 100.0


class CommandHandler:
    """Handle the messages a ground station sends one vehicle.

    Parameters
    ----------
    link : MavlinkLink
        The link the answers go out on (``link.mav``) and its telemetry.
    """

    def __init__(self, link: MavlinkLink):
        self.link = link
        self.vehicle = link.vehicle
        self.sysid = link.sysid
        self.compid = link.compid
        self.telemetry = link.telemetry
        self.unsupported_commands = 0
        self.handlers = {
            "HEARTBEAT": self._on_heartbeat,
            "COMMAND_LONG": self._on_command_long,
            "COMMAND_INT": self._on_command_int,
            "SET_POSITION_TARGET_LOCAL_NED": self._on_position_target_local,
            "SET_POSITION_TARGET_GLOBAL_INT": self._on_position_target_global,
            "PARAM_REQUEST_LIST": self._on_param_request_list,
            "PARAM_REQUEST_READ": self._on_param_request_read,
            "PARAM_SET": self._on_param_set,
            "MISSION_REQUEST_LIST": self._on_mission_request_list,
            "MISSION_COUNT": self._on_mission_count,
            "TIMESYNC": self._on_timesync,
        }

    @property
    def mav(self) -> mavlink.MAVLink:
        return self.link.mav

    def _for_us(self, msg) -> bool:
        system = getattr(msg, "target_system", 0)
        component = getattr(msg, "target_component", 0)
        return system in (0, self.sysid) and component in (0, self.compid)

    def _on_heartbeat(self, msg) -> None:
        if msg.get_srcSystem() != self.sysid and msg.type == mavlink.MAV_TYPE_GCS:
            self.vehicle.autopilot.gcs_heartbeat()

    def _on_timesync(self, msg) -> None:
        if msg.tc1 == 0:
            self.mav.timesync_send(time.monotonic_ns(), msg.ts1)

    def _on_mission_request_list(self, msg) -> None:
        if self._for_us(msg):
            self.mav.mission_count_send(
                msg.get_srcSystem(), msg.get_srcComponent(), 0, msg.mission_type
            )

    def _on_mission_count(self, msg) -> None:
        if self._for_us(msg):
            self.mav.mission_ack_send(
                msg.get_srcSystem(),
                msg.get_srcComponent(),
                mavlink.MAV_MISSION_UNSUPPORTED,
                msg.mission_type,
            )
            self.vehicle.autopilot.say("Missions are not supported by the simulator")

    # -- parameters ----------------------------------------------------------------------------

    def _send_param(self, name: str) -> None:
        names = list(PARAMETERS)
        value = getattr(self.vehicle.autopilot.config, PARAMETERS[name][0])
        kind = mavlink.MAV_PARAM_TYPE_REAL32
        if name == "NAV_DLL_ACT":
            value = {action: number for number, action in NAV_DLL_ACT.items()}[value]
        if name in INT_PARAMETERS:
            value, kind = _bytewise(round(value)), mavlink.MAV_PARAM_TYPE_INT32
        self.mav.param_value_send(name.encode(), float(value), kind, len(names), names.index(name))

    def _on_param_request_list(self, msg) -> None:
        if self._for_us(msg):
            for name in PARAMETERS:
                self._send_param(name)

    def _on_param_request_read(self, msg) -> None:
        if not self._for_us(msg):
            return
        names = list(PARAMETERS)
        name = _param_name(msg.param_id)
        if name in PARAMETERS:
            self._send_param(name)
        elif 0 <= msg.param_index < len(names):
            self._send_param(names[msg.param_index])

    def _on_param_set(self, msg) -> None:
        if not self._for_us(msg):
            return
        name = _param_name(msg.param_id)
        if name not in PARAMETERS:
            return  # PX4 stays silent on unknown parameters too
        field, (low, high) = PARAMETERS[name]
        value: Any = msg.param_value
        if name in INT_PARAMETERS:
            value = _int_of(value) if msg.param_type == mavlink.MAV_PARAM_TYPE_INT32 else value
        if low <= value <= high:  # NaN fails too
            if name == "NAV_DLL_ACT":
                value = NAV_DLL_ACT.get(int(value), None)
            if value is not None:
                ap = self.vehicle.autopilot
                changes: dict[str, Any] = {field: value if isinstance(value, str) else float(value)}
                ap.config = replace(ap.config, **changes)
        self._send_param(name)  # the value now in force: a refused change shows as the old one

    # -- setpoints -----------------------------------------------------------------------------

    def _on_position_target_local(self, msg) -> None:
        if not self._for_us(msg):
            return
        v = self.vehicle
        mask = msg.type_mask
        frame = msg.coordinate_frame
        est = v.estimate
        use_xy = not mask & 0b011
        use_z = not mask & 0b100
        velocity = (
            msg.vx if not mask & 0b001000 else 0.0,
            msg.vy if not mask & 0b010000 else 0.0,
            msg.vz if not mask & 0b100000 else 0.0,
        )
        north, east, down = msg.x, msg.y, msg.z
        # Acceleration alone (position and velocity ignored): flown without the velocity loop.
        acceleration = None
        if mask & 0b111111 == 0b111111 and not mask & 0b111000000:
            acceleration = (msg.afx, msg.afy, msg.afz)
        if frame in (mavlink.MAV_FRAME_BODY_NED, mavlink.MAV_FRAME_BODY_OFFSET_NED):
            velocity = body_to_ned(est.attitude, velocity)
            if acceleration is not None:
                acceleration = body_to_ned(est.attitude, acceleration)
        if frame == mavlink.MAV_FRAME_BODY_OFFSET_NED:
            dn, de, dd = body_to_ned(est.attitude, (north, east, down))
            north, east, down = est.position[0] + dn, est.position[1] + de, est.position[2] + dd
        elif frame == mavlink.MAV_FRAME_LOCAL_OFFSET_NED:
            north, east, down = (
                est.position[0] + north,
                est.position[1] + east,
                est.position[2] + down,
            )
        elif frame not in (mavlink.MAV_FRAME_LOCAL_NED, mavlink.MAV_FRAME_BODY_NED):
            raise ValueError(f"unsupported setpoint frame {frame}")
        self._offboard(
            north if use_xy else None,
            east if use_xy else None,
            down if use_z else None,
            velocity,
            msg.yaw if not mask & 1024 else None,
            msg.yaw_rate if not mask & 2048 else 0.0,
            acceleration,
        )

    def _on_position_target_global(self, msg) -> None:
        if not self._for_us(msg):
            return
        v = self.vehicle
        mask = msg.type_mask
        alt = msg.alt
        if msg.coordinate_frame in (
            mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
            mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
        ):
            alt += v.config.origin[2] - v.autopilot.home[2]
        self._check_global(msg.lat_int / 1e7, msg.lon_int / 1e7, alt)
        north, east, down = v.global_to_ned(msg.lat_int / 1e7, msg.lon_int / 1e7, alt)
        use_xy = not mask & 0b011
        self._offboard(
            north if use_xy else None,
            east if use_xy else None,
            down if not mask & 0b100 else None,
            (
                msg.vx if not mask & 0b001000 else 0.0,
                msg.vy if not mask & 0b010000 else 0.0,
                msg.vz if not mask & 0b100000 else 0.0,
            ),
            msg.yaw if not mask & 1024 else None,
            msg.yaw_rate if not mask & 2048 else 0.0,
        )

    def _offboard(self, north, east, down, velocity, yaw, yaw_rate, acceleration=None) -> None:
        values = [x for x in (north, east, down, yaw, yaw_rate, *velocity) if x is not None]
        if acceleration is not None:
            if not all(math.isfinite(x) for x in acceleration):
                raise ValueError("setpoint has non-finite values")
            if math.hypot(*acceleration) > Limits.acceleration_m_s2:
                raise ValueError("setpoint acceleration out of range")
        if not all(math.isfinite(x) for x in values):
            raise ValueError("setpoint has non-finite values")
        if north is not None and math.hypot(north, east or 0.0) > Limits.range_m:
            raise ValueError("setpoint too far from the origin")
        if down is not None and not (-Limits.altitude_m[1] <= down <= -Limits.altitude_m[0]):
            raise ValueError("setpoint altitude out of range")
        if math.hypot(*velocity) > Limits.speed_m_s or abs(yaw_rate) > Limits.yaw_rate_rad_s:
            raise ValueError("setpoint velocity out of range")
        if yaw is not None and abs(yaw) > math.radians(Limits.yaw_deg) * 2:
            raise ValueError("setpoint yaw out of range")
        ap = self.vehicle.autopilot
        ap.offboard_setpoint(
            OffboardSetpoint(north, east, down, velocity, yaw, yaw_rate, ap.link_now, acceleration)
        )

    # -- commands ------------------------------------------------------------------------------

    def _on_command_long(self, msg) -> None:
        if not self._for_us(msg):
            return
        params = (msg.param1, msg.param2, msg.param3, msg.param4)
        self._command(msg, msg.command, params, msg.param5, msg.param6, msg.param7, None)

    def _on_command_int(self, msg) -> None:
        if not self._for_us(msg):
            return
        params = (msg.param1, msg.param2, msg.param3, msg.param4)
        x = math.nan if msg.x == INT32_MAX else msg.x / 1e7
        y = math.nan if msg.y == INT32_MAX else msg.y / 1e7
        self._command(msg, msg.command, params, x, y, msg.z, msg.frame)

    def _ack(self, msg, command: int, result: int) -> None:
        self.mav.command_ack_send(
            command, int(result), 0, 0, msg.get_srcSystem(), msg.get_srcComponent()
        )

    def _command(self, msg, command: int, p, x: float, y: float, z: float, frame) -> None:
        try:
            result = self._execute(command, p, x, y, z, frame)
        except (ValueError, TypeError, OverflowError) as error:
            self.vehicle.autopilot.say(
                f"Command {command} rejected: {error}"[:100], Severity.WARNING
            )
            result = Result.DENIED
        if result == Result.UNSUPPORTED:
            self.unsupported_commands += 1
        self._ack(msg, command, result)

    def _check_global(self, lat: float, lon: float, alt: float) -> None:
        """ValueError unless ``lat, lon`` are both NaN (here) or on the globe within
        :attr:`Limits.range_m` of the origin, and ``alt`` is NaN or within
        :attr:`Limits.altitude_m`."""
        if math.isfinite(lat) or math.isfinite(lon) or math.isinf(lat) or math.isinf(lon):
            if not (-90.0 <= lat <= 90.0):
                raise ValueError(f"latitude {lat:.6g} out of range")
            if not (-180.0 <= lon <= 180.0):
                raise ValueError(f"longitude {lon:.6g} out of range")
            north, east, _ = self.vehicle.global_to_ned(lat, lon, 0.0)
            if math.hypot(north, east) > Limits.range_m:
                raise ValueError(f"target {math.hypot(north, east) / 1000:.0f} km away")
        low, high = Limits.altitude_m
        if not (math.isnan(alt) or low <= alt <= high):
            raise ValueError(f"altitude {alt:.6g} m out of range")

    def _to_local(self, lat: float, lon: float, alt: float, frame) -> tuple[float, float, float]:
        """A command's global position (NaN parts: current position) to local NED.

        The altitude is taken as AMSL whatever ``frame`` says, as PX4 does for DO_ORBIT and
        DO_REPOSITION: MAVSDK 4 sends ``do_orbit`` with MAV_FRAME_GLOBAL_RELATIVE_ALT but an
        AMSL altitude, and PX4 flies it at that AMSL altitude.
        """
        self._check_global(lat, lon, alt)
        v = self.vehicle
        est = v.estimate
        if math.isfinite(lat) and math.isfinite(lon):
            north, east, _ = v.global_to_ned(lat, lon, v.config.origin[2])
        else:
            north, east = est.position[0], est.position[1]
        down = v.config.origin[2] - alt if math.isfinite(alt) else math.nan
        return north, east, down

    def _execute(self, command: int, p, x: float, y: float, z: float, frame) -> Result:
        v = self.vehicle
        ap = v.autopilot
        C = mavlink
        if command == C.MAV_CMD_COMPONENT_ARM_DISARM:
            if p[0] not in (0.0, 1.0):
                raise ValueError(f"param1 must be 1 (arm) or 0 (disarm), got {p[0]:.6g}")
            force = round(p[1]) == FORCE_MAGIC if math.isfinite(p[1]) else False
            if p[0] == 1.0:
                return ap.arm(force).result
            return ap.disarm(force).result
        if command == C.MAV_CMD_NAV_TAKEOFF:
            self._check_global(math.nan, math.nan, z)  # its latitude and longitude are unused
            altitude = None
            if math.isfinite(z):
                altitude = z - (v.config.origin[2] - ap.home[2])  # AMSL -> above home
            return ap.takeoff(altitude).result
        if command == C.MAV_CMD_NAV_LAND:
            return ap.land().result
        if command == C.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            return ap.return_to_launch().result
        if command == C.MAV_CMD_DO_SET_MODE:
            if not int(p[0]) & C.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
                ap.say("Only PX4 custom modes are supported", Severity.WARNING)
                return Result.UNSUPPORTED
            return ap.set_px4_mode(int(p[1]), int(p[2])).result
        if command == C.MAV_CMD_DO_REPOSITION:
            _check_speed(p[0])
            _check_yaw(p[3])
            if all(math.isnan(value) for value in (x, y, z, p[3])):
                return ap.pause().result  # PX4: "all three set to NaN - pause vehicle"
            north, east, down = self._to_local(x, y, z, frame)
            speed = p[0] if p[0] > 0 else None
            yaw = math.radians(p[3]) if math.isfinite(p[3]) else None
            return ap.reposition(north, east, down, speed, yaw).result
        if command == C.MAV_CMD_DO_ORBIT:
            _check_speed(p[1])
            north, east, down = self._to_local(x, y, z, frame)
            behaviour = int(p[2]) if math.isfinite(p[2]) else 0
            return ap.orbit(p[0], p[1], behaviour, (north, east), down).result
        if command == C.MAV_CMD_DO_CHANGE_SPEED:
            _check_speed(p[1])
            return ap.set_speed(p[1]).result
        if command == C.MAV_CMD_DO_SET_HOME:
            if p[0] >= 0.5:
                n, e, d = v.estimate.position
            else:
                n, e, d = self._to_local(x, y, z, frame)
                if not math.isfinite(d):
                    d = ap.home[2]
            return ap.set_home(n, e, d).result
        if command == C.MAV_CMD_DO_FLIGHTTERMINATION:
            if p[0] >= 0.5:
                return ap.terminate().result
            return Result.ACCEPTED
        if command == C.MAV_CMD_SET_MESSAGE_INTERVAL:
            ok = self.telemetry.set_interval(int(p[0]), p[1])
            return Result.ACCEPTED if ok else Result.UNSUPPORTED
        if command == C.MAV_CMD_REQUEST_MESSAGE:
            return Result.ACCEPTED if self.telemetry.send_message(int(p[0])) else Result.UNSUPPORTED
        if command == C.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            self.telemetry.send_message(C.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
            return Result.ACCEPTED
        if command == C.MAV_CMD_GET_HOME_POSITION:
            self.telemetry.send_message(C.MAVLINK_MSG_ID_HOME_POSITION)
            return Result.ACCEPTED
        return Result.UNSUPPORTED


def _check_speed(speed: float) -> None:
    """NaN or negative means "the default" in these commands; anything else must be sane."""
    if (math.isfinite(speed) and speed > Limits.speed_m_s) or math.isinf(speed):
        raise ValueError(f"speed {speed:.6g} m/s out of range")


def _check_yaw(yaw_deg: float) -> None:
    if not (math.isnan(yaw_deg) or abs(yaw_deg) <= Limits.yaw_deg):
        raise ValueError(f"yaw {yaw_deg:.6g} deg out of range")


def _param_name(raw) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", "replace")
    return str(raw).rstrip("\x00")
