"""The vehicle's MAVLink link over UDP: telemetry out, commands and setpoints in.

PX4 SITL's convention is kept: the vehicle *sends* to ``127.0.0.1:14540 + i`` (the "offboard
API" port) from a local socket, and answers whoever talks to it. So a ground station or
MAVSDK listens with ``udpin://0.0.0.0:14540``. Any address a valid packet arrives from is
added as a peer and gets the telemetry too (so ``udpout://`` clients aimed at the bind port
work as well).

Everything that comes in is untrusted: bytes go through pymavlink's parser in robust mode
(bad data is counted and dropped), every handler runs inside a guard that counts and drops
a message it cannot use, and unknown commands are answered ``MAV_RESULT_UNSUPPORTED``.

Telemetry rates are wall-clock rates (what a ground station sees), PX4-like defaults,
changeable with ``MAV_CMD_SET_MESSAGE_INTERVAL``.
"""

from __future__ import annotations

import logging
import math
import socket
import struct
import time
from dataclasses import replace
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from .autopilot import FlightMode, OffboardSetpoint, Result, Severity, body_to_ned
from .physics import quat_to_euler
from .vehicle import SimulatedVehicle

log = logging.getLogger(__name__)

INT32_MAX = 2**31 - 1
FORCE_MAGIC = 21196  # MAV_CMD_COMPONENT_ARM_DISARM param2: force / kill

# Message id -> default interval in seconds (PX4's "onboard" stream set, thinned).
DEFAULT_INTERVALS: dict[int, float] = {
    mavlink.MAVLINK_MSG_ID_HEARTBEAT: 1.0,
    mavlink.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
    mavlink.MAVLINK_MSG_ID_ATTITUDE: 1 / 20,
    mavlink.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: 1 / 10,
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 1 / 30,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 1 / 30,
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT: 1 / 5,
    mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 1 / 5,
    mavlink.MAVLINK_MSG_ID_HOME_POSITION: 2.0,
    mavlink.MAVLINK_MSG_ID_BATTERY_STATUS: 1.0,
    mavlink.MAVLINK_MSG_ID_VFR_HUD: 1 / 4,
    mavlink.MAVLINK_MSG_ID_ORBIT_EXECUTION_STATUS: 1 / 2,
}
MIN_INTERVAL = 1 / 100  # no stream faster than 100 Hz, whatever is asked

SENSORS = (
    mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO
    | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL
    | mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG
    | mavlink.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
    | mavlink.MAV_SYS_STATUS_AHRS
    | mavlink.MAV_SYS_STATUS_SENSOR_BATTERY
)
POSITION_SENSORS = mavlink.MAV_SYS_STATUS_SENSOR_GPS | mavlink.MAV_SYS_STATUS_PREARM_CHECK
CONTROL = (
    mavlink.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
    | mavlink.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
    | mavlink.MAV_SYS_STATUS_SENSOR_YAW_POSITION
    | mavlink.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
    | mavlink.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
    | mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
)

# Parameters a ground station may read and set: PX4 name -> AutopilotConfig field.
PARAMETERS: dict[str, str] = {
    "MIS_TAKEOFF_ALT": "takeoff_altitude",
    "MPC_TKO_SPEED": "takeoff_speed",
    "MPC_LAND_SPEED": "land_speed",
    "MPC_XY_CRUISE": "cruise_speed",
    "RTL_RETURN_ALT": "rtl_altitude",
    "COM_DISARM_LAND": "disarm_after_land_s",
    "COM_DISARM_PRFLT": "disarm_preflight_s",
    "COM_OF_LOSS_T": "offboard_loss_timeout_s",
    "COM_DL_LOSS_T": "gcs_loss_timeout_s",
    "BAT_LOW_THR": "battery_low",
    "BAT_CRIT_THR": "battery_critical",
}


class MavlinkLink:
    """Serve one :class:`SimulatedVehicle` over UDP as a PX4-like autopilot.

    Parameters
    ----------
    vehicle : SimulatedVehicle
    remote : (host, port)
        Where telemetry goes before anyone has talked to us (MAVSDK's ``udpin`` port).
    sysid, compid : int
        MAVLink identity (PX4: 1, 1).
    bind : (host, port)
        Local address; port 0 picks a free one.

    Call :meth:`poll` often (it reads and handles every pending datagram) and
    :meth:`send_due` with the wall time to stream telemetry.
    """

    def __init__(
        self,
        vehicle: SimulatedVehicle,
        remote: tuple[str, int],
        sysid: int = 1,
        compid: int = 1,
        bind: tuple[str, int] = ("0.0.0.0", 0),
    ):
        if not 1 <= sysid <= 255:
            raise ValueError(f"MAVLink system id must be 1..255, got {sysid}")
        self.vehicle = vehicle
        self.sysid = sysid
        self.compid = compid
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.bind(bind)
        self.sock.setblocking(False)
        self.peers: list[tuple[str, int]] = [remote]
        self.mav = mavlink.MAVLink(self, srcSystem=sysid, srcComponent=compid)
        self.mav.robust_parsing = True
        self.intervals = dict(DEFAULT_INTERVALS)
        self._next_send = {msg_id: 0.0 for msg_id in self.intervals}
        self._last_heartbeat_state: tuple | None = None
        self._statustext_id = 0
        self.received = 0
        self.bad_packets = 0
        self.dropped_messages = 0
        self.unsupported_commands = 0
        self._handlers = {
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
    def local_port(self) -> int:
        return self.sock.getsockname()[1]

    def close(self) -> None:
        self.sock.close()

    # -- sending -------------------------------------------------------------------------------

    def write(self, data: bytes) -> None:
        """File-like sink for pymavlink: one datagram to every peer."""
        for peer in self.peers:
            try:
                self.sock.sendto(data, peer)
            except OSError:  # peer not listening yet (ICMP refused) or unreachable
                pass

    def send_due(self, wall: float) -> None:
        """Stream every telemetry message whose interval has elapsed, and STATUSTEXTs."""
        ap = self.vehicle.autopilot
        state = (ap.armed, ap.mode, ap.failsafe, ap.ready, ap.terminated)
        if state != self._last_heartbeat_state:
            # Not PX4 (which waits for the 1 Hz tick), but harmless and makes mode and
            # arming changes visible to MAVSDK at once.
            self._last_heartbeat_state = state
            self._next_send[mavlink.MAVLINK_MSG_ID_HEARTBEAT] = 0.0
        for msg_id, interval in self.intervals.items():
            if interval <= 0 or wall < self._next_send.get(msg_id, 0.0):
                continue
            self._next_send[msg_id] = wall + interval
            self.send_message(msg_id)
        while ap.messages:
            severity, text = ap.messages.popleft()
            self.send_statustext(severity, text)

    def send_statustext(self, severity: int, text: str) -> None:
        raw = text.encode("utf-8", "replace")
        if len(raw) <= 50:
            self.mav.statustext_send(severity, raw)
            return
        # Chunked STATUSTEXT (MAVLink 2): same id, chunk_seq 0.., last chunk shorter than 50.
        self._statustext_id = self._statustext_id % 65535 + 1
        chunks = [raw[i : i + 50] for i in range(0, len(raw), 50)]
        if len(chunks[-1]) == 50:
            chunks.append(b"")
        for seq, chunk in enumerate(chunks):
            self.mav.statustext_send(severity, chunk, self._statustext_id, seq)

    def send_message(self, msg_id: int) -> bool:
        """Send one message by id now; ``False`` if this vehicle cannot produce it."""
        v = self.vehicle
        ap = v.autopilot
        est = v.estimate
        boot_ms = int(v.time * 1000) & 0xFFFFFFFF
        mav = self.mav
        if msg_id == mavlink.MAVLINK_MSG_ID_HEARTBEAT:
            mav.heartbeat_send(
                mavlink.MAV_TYPE_QUADROTOR,
                mavlink.MAV_AUTOPILOT_PX4,
                self._base_mode(),
                ap.mode.custom_mode,
                self._system_status(),
                3,
            )
        elif msg_id == mavlink.MAVLINK_MSG_ID_SYS_STATUS:
            present = SENSORS | POSITION_SENSORS | CONTROL
            health = SENSORS | CONTROL | (POSITION_SENSORS if ap.ready else 0)
            mav.sys_status_send(
                present,
                present,
                health,
                250,
                int(v.quad.battery_voltage() * 1000),
                int(v.state.battery_current * 100),
                round(v.state.battery_charge * 100),
                0,
                0,
                0,
                0,
                0,
                0,
            )
        elif msg_id == mavlink.MAVLINK_MSG_ID_ATTITUDE:
            roll, pitch, yaw = quat_to_euler(est.attitude)
            mav.attitude_send(boot_ms, roll, pitch, yaw, *est.rates)
        elif msg_id == mavlink.MAVLINK_MSG_ID_ATTITUDE_QUATERNION:
            mav.attitude_quaternion_send(boot_ms, *est.attitude, *est.rates)
        elif msg_id == mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED:
            mav.local_position_ned_send(boot_ms, *est.position, *est.velocity)
        elif msg_id == mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT:
            lat, lon, alt = v.ned_to_global(*est.position)
            yaw = quat_to_euler(est.attitude)[2]
            vn, ve, vd = est.velocity
            mav.global_position_int_send(
                boot_ms,
                round(lat * 1e7),
                round(lon * 1e7),
                round(alt * 1000),
                round((ap.home[2] - est.position[2]) * 1000),
                _int16(vn * 100),
                _int16(ve * 100),
                _int16(vd * 100),
                round(math.degrees(yaw) % 360 * 100) % 36000,
            )
        elif msg_id == mavlink.MAVLINK_MSG_ID_GPS_RAW_INT:
            lat, lon, alt = v.ned_to_global(*est.position)
            vn, ve, _ = est.velocity
            mav.gps_raw_int_send(
                int(v.time * 1e6),
                3,
                round(lat * 1e7),
                round(lon * 1e7),
                round(alt * 1000),
                70,
                110,
                int(math.hypot(vn, ve) * 100),
                int(math.degrees(math.atan2(ve, vn)) % 360 * 100) % 36000,
                14,
            )
        elif msg_id == mavlink.MAVLINK_MSG_ID_EXTENDED_SYS_STATE:
            mav.extended_sys_state_send(mavlink.MAV_VTOL_STATE_UNDEFINED, int(ap.landed_state))
        elif msg_id == mavlink.MAVLINK_MSG_ID_HOME_POSITION:
            hn, he, hd = ap.home
            lat, lon, alt = v.ned_to_global(hn, he, hd)
            mav.home_position_send(
                round(lat * 1e7),
                round(lon * 1e7),
                round(alt * 1000),
                hn,
                he,
                hd,
                (1.0, 0.0, 0.0, 0.0),
                0.0,
                0.0,
                0.0,
                int(v.time * 1e6),
            )
        elif msg_id == mavlink.MAVLINK_MSG_ID_BATTERY_STATUS:
            p = v.config.airframe
            used_mah = (1.0 - v.state.battery_charge) * p.battery_capacity_mah
            voltages = [int(v.quad.battery_voltage() * 1000)] + [65535] * 9
            mav.battery_status_send(
                0,
                mavlink.MAV_BATTERY_FUNCTION_ALL,
                mavlink.MAV_BATTERY_TYPE_LIPO,
                2500,
                voltages,
                int(v.state.battery_current * 100),
                int(used_mah),
                -1,
                round(v.state.battery_charge * 100),
            )
        elif msg_id == mavlink.MAVLINK_MSG_ID_VFR_HUD:
            vn, ve, vd = est.velocity
            yaw = quat_to_euler(est.attitude)[2]
            throttle = int(100 * v.state.thrust / v.config.airframe.max_thrust)
            mav.vfr_hud_send(
                math.hypot(vn, ve),
                math.hypot(vn, ve),
                int(math.degrees(yaw) % 360),
                throttle,
                v.config.home[2] - est.position[2],
                -vd,
            )
        elif msg_id == mavlink.MAVLINK_MSG_ID_ORBIT_EXECUTION_STATUS:
            orbit = ap.orbit_status()
            if orbit is None:
                return True
            lat, lon, alt = v.ned_to_global(orbit["north"], orbit["east"], orbit["down"])
            mav.orbit_execution_status_send(
                int(v.time * 1e6),
                orbit["radius"] * orbit["direction"],
                mavlink.MAV_FRAME_GLOBAL,
                round(lat * 1e7),
                round(lon * 1e7),
                alt,
            )
        elif msg_id == mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            capabilities = (
                mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT
                | mavlink.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
                | mavlink.MAV_PROTOCOL_CAPABILITY_MISSION_INT
                | mavlink.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                | mavlink.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
                | mavlink.MAV_PROTOCOL_CAPABILITY_MAVLINK2
            )
            mav.autopilot_version_send(
                capabilities,
                (1 << 24) | (15 << 16) | (0 << 8) | 255,  # 1.15.0 release, like PX4 v1.15
                0,
                0,
                0,
                [0] * 8,
                [0] * 8,
                [0] * 8,
                0,
                0,
                0x5349_4D00_0000_0000 | self.sysid,  # "SIM" + sysid
            )
        else:
            return False
        return True

    def _base_mode(self) -> int:
        ap = self.vehicle.autopilot
        base = mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | mavlink.MAV_MODE_FLAG_STABILIZE_ENABLED
        if ap.mode is FlightMode.OFFBOARD:
            pass  # PX4: 0x11 / 0x91
        elif ap.mode is FlightMode.ORBIT:
            base |= (
                mavlink.MAV_MODE_FLAG_GUIDED_ENABLED | mavlink.MAV_MODE_FLAG_MANUAL_INPUT_ENABLED
            )
        else:
            base |= mavlink.MAV_MODE_FLAG_GUIDED_ENABLED | mavlink.MAV_MODE_FLAG_AUTO_ENABLED
        if ap.armed:
            base |= mavlink.MAV_MODE_FLAG_SAFETY_ARMED
        return base

    def _system_status(self) -> int:
        ap = self.vehicle.autopilot
        if ap.terminated:
            return mavlink.MAV_STATE_FLIGHT_TERMINATION
        if not ap.ready:
            return mavlink.MAV_STATE_UNINIT
        if ap.failsafe and ap.armed:
            return mavlink.MAV_STATE_CRITICAL
        return mavlink.MAV_STATE_ACTIVE if ap.armed else mavlink.MAV_STATE_STANDBY

    # -- receiving -----------------------------------------------------------------------------

    def poll(self, wall: float | None = None) -> int:
        """Read and handle every pending datagram; return how many messages were handled."""
        handled = 0
        self.vehicle.autopilot.link_now = time.monotonic() if wall is None else wall
        for _ in range(1000):  # bounded: a flood cannot starve the physics
            try:
                data, address = self.sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:  # ConnectionRefused from an earlier send to a closed port
                continue
            try:
                messages = self.mav.parse_buffer(data) or []
            except Exception:
                self.bad_packets += 1
                self.mav = self._fresh_parser()
                continue
            good = False
            for msg in messages:
                if msg.get_type() == "BAD_DATA":
                    self.bad_packets += 1
                    continue
                good = True
                handled += 1
                self._handle(msg)
            if good and address not in self.peers:
                self.peers.append(address)
        return handled

    def _fresh_parser(self) -> mavlink.MAVLink:
        mav = mavlink.MAVLink(self, srcSystem=self.sysid, srcComponent=self.compid)
        mav.robust_parsing = True
        mav.seq = self.mav.seq
        return mav

    def _handle(self, msg) -> None:
        self.received += 1
        handler = self._handlers.get(msg.get_type())
        if handler is None:
            return
        try:
            handler(msg)
        except (ValueError, TypeError, OverflowError, struct.error, ZeroDivisionError) as error:
            # A message with fields we cannot use (NaN where an int is needed...): drop it.
            self.dropped_messages += 1
            log.debug("dropped %s: %s", msg.get_type(), error)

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
        value = float(getattr(self.vehicle.autopilot.config, PARAMETERS[name]))
        self.mav.param_value_send(
            name.encode(), value, mavlink.MAV_PARAM_TYPE_REAL32, len(names), names.index(name)
        )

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
        if name not in PARAMETERS or not math.isfinite(msg.param_value):
            return  # PX4 stays silent on unknown parameters too
        ap = self.vehicle.autopilot
        changes: dict[str, Any] = {PARAMETERS[name]: float(msg.param_value)}
        ap.config = replace(ap.config, **changes)
        self._send_param(name)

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
        if frame in (mavlink.MAV_FRAME_BODY_NED, mavlink.MAV_FRAME_BODY_OFFSET_NED):
            velocity = body_to_ned(est.attitude, velocity)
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
            alt += v.config.home[2] - v.autopilot.home[2]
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

    def _offboard(self, north, east, down, velocity, yaw, yaw_rate) -> None:
        values = [x for x in (north, east, down, yaw, yaw_rate, *velocity) if x is not None]
        if not all(math.isfinite(x) for x in values):
            raise ValueError("setpoint has non-finite values")
        ap = self.vehicle.autopilot
        ap.offboard_setpoint(
            OffboardSetpoint(north, east, down, velocity, yaw, yaw_rate, received=ap.link_now)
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

    def _to_local(self, lat: float, lon: float, alt: float, frame) -> tuple[float, float, float]:
        """A command's global position (NaN parts: current position) to local NED.

        The altitude is taken as AMSL whatever ``frame`` says, as PX4 does for DO_ORBIT and
        DO_REPOSITION: MAVSDK 4 sends ``do_orbit`` with MAV_FRAME_GLOBAL_RELATIVE_ALT but an
        AMSL altitude, and PX4 flies it at that AMSL altitude.
        """
        v = self.vehicle
        est = v.estimate
        if math.isfinite(lat) and math.isfinite(lon):
            north, east, _ = v.global_to_ned(lat, lon, v.config.home[2])
        else:
            north, east = est.position[0], est.position[1]
        down = v.config.home[2] - alt if math.isfinite(alt) else math.nan
        return north, east, down

    def _execute(self, command: int, p, x: float, y: float, z: float, frame) -> Result:
        v = self.vehicle
        ap = v.autopilot
        C = mavlink
        if command == C.MAV_CMD_COMPONENT_ARM_DISARM:
            force = round(p[1]) == FORCE_MAGIC if math.isfinite(p[1]) else False
            if p[0] >= 0.5:
                return ap.arm(force).result
            return ap.disarm(force).result
        if command == C.MAV_CMD_NAV_TAKEOFF:
            altitude = None
            if math.isfinite(z):
                altitude = z - (v.config.home[2] - ap.home[2])  # AMSL -> above home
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
            north, east, down = self._to_local(x, y, z, frame)
            speed = p[0] if p[0] > 0 else None
            yaw = math.radians(p[3]) if math.isfinite(p[3]) else None
            return ap.reposition(north, east, down, speed, yaw).result
        if command == C.MAV_CMD_DO_ORBIT:
            north, east, down = self._to_local(x, y, z, frame)
            behaviour = int(p[2]) if math.isfinite(p[2]) else 0
            return ap.orbit(p[0], p[1], behaviour, (north, east), down).result
        if command == C.MAV_CMD_DO_CHANGE_SPEED:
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
        if command == C.MAV_CMD_DO_PAUSE_CONTINUE:
            return ap.hold().result if p[0] < 0.5 else Result.ACCEPTED
        if command == C.MAV_CMD_SET_MESSAGE_INTERVAL:
            msg_id = int(p[0])
            interval_us = p[1]
            if interval_us < 0:
                self.intervals[msg_id] = 0.0
            elif interval_us == 0:
                self.intervals[msg_id] = DEFAULT_INTERVALS.get(msg_id, 0.0)
            else:
                if not self._can_send(msg_id):
                    return Result.UNSUPPORTED
                self.intervals[msg_id] = max(MIN_INTERVAL, interval_us / 1e6)
            self._next_send[msg_id] = 0.0
            return Result.ACCEPTED
        if command == C.MAV_CMD_REQUEST_MESSAGE:
            return Result.ACCEPTED if self.send_message(int(p[0])) else Result.UNSUPPORTED
        if command == C.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES:
            self.send_message(C.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
            return Result.ACCEPTED
        if command == C.MAV_CMD_GET_HOME_POSITION:
            self.send_message(C.MAVLINK_MSG_ID_HOME_POSITION)
            return Result.ACCEPTED
        return Result.UNSUPPORTED

    def _can_send(self, msg_id: int) -> bool:
        return msg_id in DEFAULT_INTERVALS or msg_id == mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION


def _param_name(raw) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", "replace")
    return str(raw).rstrip("\x00")


def _int16(value: float) -> int:
    return max(-32768, min(32767, round(value)))
