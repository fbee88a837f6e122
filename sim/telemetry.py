"""The simulated vehicle's telemetry, encoded as PX4 sends it: which streams, how often, and
every message MAVSDK or a ground station reads (heartbeat, status, attitude, positions,
home, battery, orbit status, autopilot version).

Rates are wall-clock rates (what a ground station sees), PX4-like defaults, changeable with
``MAV_CMD_SET_MESSAGE_INTERVAL`` (:mod:`sim.commands`).
"""

from __future__ import annotations

import logging
import math
import struct
from typing import TYPE_CHECKING

from pymavlink.dialects.v20 import common as mavlink

from .physics import quat_to_euler
from .px4_types import FlightMode

if TYPE_CHECKING:
    from .mavlink_link import MavlinkLink

log = logging.getLogger(__name__)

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


class Telemetry:
    """The telemetry streams of one link: their intervals, and an encoder per message.

    Parameters
    ----------
    link : MavlinkLink
        Whose encoder (``link.mav``) and vehicle the messages use.
    """

    def __init__(self, link: MavlinkLink):
        self.link = link
        self.vehicle = link.vehicle
        self.sysid = link.sysid
        self.intervals = dict(DEFAULT_INTERVALS)
        self._next_send = {msg_id: 0.0 for msg_id in self.intervals}
        self._statustext_id = 0

    @property
    def mav(self) -> mavlink.MAVLink:
        return self.link.mav

    def set_interval(self, msg_id: int, interval_us: float) -> bool:
        """Apply ``MAV_CMD_SET_MESSAGE_INTERVAL``: < 0 stops, 0 restores the default."""
        if interval_us < 0:
            self.intervals[msg_id] = 0.0
        elif interval_us == 0:
            self.intervals[msg_id] = DEFAULT_INTERVALS.get(msg_id, 0.0)
        else:
            if not self.can_send(msg_id):
                return False
            self.intervals[msg_id] = max(MIN_INTERVAL, interval_us / 1e6)
        self._next_send[msg_id] = 0.0
        return True

    def can_send(self, msg_id: int) -> bool:
        return msg_id in DEFAULT_INTERVALS or msg_id == mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION

    def send_due(self, wall: float) -> None:
        """Stream every telemetry message whose interval has elapsed, and STATUSTEXTs."""
        # As PX4: mode and arming changes show only in the next 1 Hz heartbeat (a ground
        # station sees an orbit begin up to a second after it did).
        ap = self.vehicle.autopilot
        for msg_id, interval in self.intervals.items():
            if interval <= 0 or wall < self._next_send.get(msg_id, 0.0):
                continue
            self._next_send[msg_id] = wall + interval
            try:
                self.send_message(msg_id)
            except (struct.error, OverflowError, ValueError, TypeError) as error:
                # A value beyond the message's wire type: that message is lost, not the link.
                self.link.send_errors += 1
                if self.link.send_errors <= 10:
                    log.warning("sim: message %d not sent: %s", msg_id, error)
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
                v.config.origin[2] - est.position[2],
                -vd,
            )
        elif msg_id == mavlink.MAVLINK_MSG_ID_ORBIT_EXECUTION_STATUS:
            orbit = ap.orbit_status()
            if orbit is None:
                return True
            lat, lon, alt = v.ned_to_global(orbit.north, orbit.east, orbit.down)
            mav.orbit_execution_status_send(
                int(v.time * 1e6),
                orbit.radius * orbit.direction,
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


def _int16(value: float) -> int:
    return max(-32768, min(32767, round(value)))
