"""The MAVLink link at the byte level: garbage, malformed messages, offboard loss, the log.

A raw pymavlink "ground station" on a loopback socket plays the other end, so the tests
can send exactly what MAVSDK never would.
"""

from __future__ import annotations

import itertools
import math
import os
import socket
import time

import pytest
from pymavlink.dialects.v20 import common as mavlink

from sim import SimSettings, running
from sim.flightlog import COLUMNS, read_flight_log


class RawStation:
    """A minimal MAVLink peer: binds the vehicle's target port, talks back to its source."""

    def __init__(self, port: int):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", port))
        self.sock.settimeout(0.2)
        self.mav = mavlink.MAVLink(self, srcSystem=245, srcComponent=190)
        self.mav.robust_parsing = True
        self.vehicle: tuple[str, int] | None = None
        self.seen: list = []

    def write(self, data: bytes) -> None:
        self.send_raw(data)

    def send_raw(self, data: bytes) -> None:
        assert self.vehicle is not None, "no vehicle heard yet"
        self.sock.sendto(data, self.vehicle)

    def receive(self, seconds: float) -> list:
        end = time.monotonic() + seconds
        got = []
        while time.monotonic() < end:
            try:
                data, address = self.sock.recvfrom(65535)
            except TimeoutError:
                continue
            self.vehicle = address
            for msg in self.mav.parse_buffer(data) or []:
                if msg.get_type() != "BAD_DATA":
                    got.append(msg)
        self.seen.extend(got)
        return got

    def wait(self, kind: str, seconds: float = 10.0, predicate=lambda m: True):
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            for msg in self.receive(0.05):
                if msg.get_type() == kind and predicate(msg):
                    return msg
        raise AssertionError(f"no {kind} within {seconds} s")

    def command(self, command: int, *params: float, sysid: int = 1) -> int:
        params = (list(params) + [0.0] * 7)[:7]
        self.mav.command_long_send(sysid, 1, command, 0, *params)
        ack = self.wait("COMMAND_ACK", 10.0, lambda m: m.command == command)
        return ack.result

    def heartbeat(self) -> None:
        self.mav.heartbeat_send(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)

    def close(self) -> None:
        self.sock.close()


@pytest.fixture
def station(port):
    s = RawStation(port)
    yield s
    s.close()


def test_garbage_and_malformed_mavlink_never_crash_the_vehicle(port, station):
    with running(SimSettings(base_port=port, speed=4.0, estimator_ready_s=0.3)) as sim:
        station.wait("HEARTBEAT")
        rng = __import__("numpy").random.default_rng(0)
        for size in (1, 7, 50, 280, 2000, 60000):
            station.send_raw(rng.integers(0, 256, size, dtype="uint8").tobytes())
        station.send_raw(b"\xfd" * 300)  # MAVLink 2 start bytes with nothing valid after
        station.send_raw(b"\xfe\x09" + os.urandom(20))  # a MAVLink 1 header, bad CRC
        station.send_raw(b"")
        # Well-formed but useless: unknown message kinds, NaN commands, absurd setpoints.
        station.mav.command_long_send(1, 1, 400, 0, math.nan, math.nan, 0, 0, 0, 0, 0)
        station.mav.command_long_send(1, 1, 192, 0, -1, 0, 0, math.nan, 1e30, -1e30, math.inf)
        station.mav.command_int_send(1, 1, 6, 34, 0, 0, 1e9, math.nan, 0, 0, 2**31 - 1, 0, 0)
        station.mav.set_position_target_local_ned_send(0, 1, 1, 1, 0, *([math.nan] * 11))
        station.mav.set_position_target_local_ned_send(0, 1, 1, 99, 0, *([0.0] * 11))
        station.mav.param_set_send(1, 1, b"MIS_TAKEOFF_ALT", math.nan, 9)
        station.mav.param_request_read_send(1, 1, b"NO_SUCH_PARAM", 500)
        station.mav.debug_send(0, 1, 2.0)
        assert station.command(31999) == mavlink.MAV_RESULT_UNSUPPORTED  # unknown command
        # Still alive, still answering, still flying normally.
        assert sim.links[0].bad_packets >= 5
        assert station.command(400, 1.0) == mavlink.MAV_RESULT_ACCEPTED
        assert station.command(22, *([math.nan] * 6), 489.4 + 3.0) == mavlink.MAV_RESULT_ACCEPTED
        station.wait("GLOBAL_POSITION_INT", 30.0, lambda m: abs(m.relative_alt / 1000 - 3.0) < 0.2)
        assert sim._thread is not None and sim._thread.is_alive()


def test_commands_for_another_system_are_ignored_and_unknown_ones_unsupported(port, station):
    with running(SimSettings(base_port=port, speed=4.0, estimator_ready_s=0.3)):
        station.wait("HEARTBEAT")
        station.mav.command_long_send(42, 1, 400, 0, 1.0, 0, 0, 0, 0, 0, 0)
        assert not [m for m in station.receive(0.5) if m.get_type() == "COMMAND_ACK"]
        for command in (246, 183, 2000):  # reboot, servo, image capture
            assert station.command(command) == mavlink.MAV_RESULT_UNSUPPORTED


def test_the_brakes_limits_are_read_and_pause_continue_is_unsupported_as_on_px4(port, station):
    """The service reads MPC_ACC_HOR and MPC_JERK_AUTO at connect (PX4 SITL: 3 and 4);
    PX4 SITL answered DO_PAUSE_CONTINUE (193) UNSUPPORTED, and did nothing."""
    with running(SimSettings(base_port=port, speed=4.0, estimator_ready_s=0.3)):
        station.wait("HEARTBEAT")
        for name, value in ((b"MPC_ACC_HOR", 3.0), (b"MPC_JERK_AUTO", 4.0)):
            station.mav.param_request_read_send(1, 1, name, -1)
            answer = station.wait("PARAM_VALUE", 5.0, lambda m, n=name: m.param_id == n.decode())
            assert answer.param_value == pytest.approx(value)
        assert station.command(193, 0.0) == mavlink.MAV_RESULT_UNSUPPORTED


def test_offboard_stream_loss_over_the_link_holds(port, station):
    overrides = {"offboard_loss_timeout_s": 0.5}
    with running(SimSettings(base_port=port, speed=4.0, estimator_ready_s=0.3, **overrides)) as sim:
        station.wait("SYS_STATUS", 5.0, lambda m: m.onboard_control_sensors_health & 32)
        assert station.command(400, 1.0) == mavlink.MAV_RESULT_ACCEPTED
        assert station.command(22, *([math.nan] * 7)) == mavlink.MAV_RESULT_ACCEPTED
        station.wait("GLOBAL_POSITION_INT", 15.0, lambda m: m.relative_alt > 4700)
        # Offboard without setpoints is refused, like PX4.
        assert station.command(176, 129, 6, 0) == mavlink.MAV_RESULT_DENIED
        velocity_only = 0b110111000111
        for _ in range(10):
            station.mav.set_position_target_local_ned_send(
                0, 1, 1, 1, velocity_only, 0, 0, 0, 2.0, 0, 0, 0, 0, 0, 0, 0
            )
            station.receive(0.05)
        assert station.command(176, 129, 6, 0) == mavlink.MAV_RESULT_ACCEPTED
        heartbeats = []
        for _ in range(30):
            station.mav.set_position_target_local_ned_send(
                0, 1, 1, 1, velocity_only, 0, 0, 0, 2.0, 0, 0, 0, 0, 0, 0, 0
            )
            heartbeats += [m for m in station.receive(0.05) if m.get_type() == "HEARTBEAT"]
        heartbeat = heartbeats[-1]
        # PX4 SITL reached ~1.6 m/s of 2 so soon (its velocity integral takes up the drag)
        assert sim.vehicles[0].state.velocity[0] == pytest.approx(1.6, abs=0.35)
        assert heartbeat.custom_mode == 6 << 16 and heartbeat.base_mode == 0x91
        # Stop streaming: within the loss timeout the vehicle is back in Hold, in failsafe.
        heartbeat = station.wait("HEARTBEAT", 3.0, lambda m: m.custom_mode == (4 << 16 | 3 << 24))
        assert heartbeat.system_status == mavlink.MAV_STATE_CRITICAL
        station.receive(1.0)  # the STATUSTEXT may follow the Hold heartbeat
        texts = [m.text for m in station.seen if m.get_type() == "STATUSTEXT"]
        assert any("offboard setpoints lost" in t for t in texts)
        assert math.hypot(*sim.vehicles[0].state.velocity) < 0.5


def test_pre_arm_denial_comes_with_a_chunked_statustext(port, station):
    with running(SimSettings(base_port=port, speed=1.0, estimator_ready_s=60.0)):
        heartbeat = station.wait("HEARTBEAT")
        assert (heartbeat.type, heartbeat.autopilot) == (2, 12)
        assert heartbeat.custom_mode == 4 << 16 | 3 << 24 and heartbeat.base_mode == 0x1D
        assert heartbeat.system_status == mavlink.MAV_STATE_UNINIT
        assert station.command(400, 1.0) == mavlink.MAV_RESULT_DENIED
        station.receive(0.3)
        chunks = [m for m in station.seen if m.get_type() == "STATUSTEXT"]
        text = "".join(m.text for m in sorted(chunks, key=lambda m: m.chunk_seq))
        assert text == "Arming denied: Resolve system health failures first"
        assert chunks[0].severity == mavlink.MAV_SEVERITY_CRITICAL


def test_flight_log_records_the_flight(port, station, tmp_path):
    path = tmp_path / "flight.csv"
    config = SimSettings(base_port=port, speed=4.0, estimator_ready_s=0.3, log=path)
    with running(config):
        station.wait("SYS_STATUS", 5.0, lambda m: m.onboard_control_sensors_health & 32)
        station.command(400, 1.0)
        station.command(22, *([math.nan] * 7))
        station.wait("GLOBAL_POSITION_INT", 15.0, lambda m: m.relative_alt > 4850)
        station.receive(0.5)
        station.command(21)
        station.wait("HEARTBEAT", 20.0, lambda m: not m.base_mode & 128)
        station.receive(0.5)  # the log samples at 10 Hz of sim time: let it record the disarm
    rows = read_flight_log(path)
    assert tuple(rows[0]) == COLUMNS
    times = [float(r["time_s"]) for r in rows]
    assert all(b > a for a, b in itertools.pairwise(times))
    assert {"TAKEOFF", "HOLD", "LAND"} <= {r["mode"] for r in rows}
    assert max(-float(r["down_m"]) for r in rows) == pytest.approx(5.0, abs=0.2)
    assert rows[-1]["armed"] == "0" and rows[-1]["landed_state"] == "ON_GROUND"
    assert 9.0 < len(rows) / times[-1] < 11.0  # 10 rows per simulated second
