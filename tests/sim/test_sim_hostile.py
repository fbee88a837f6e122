"""Hostile MAVLink: out-of-range command fields are denied, one bad encode never stops the
vehicle, and peers that stop talking are forgotten.

A raw pymavlink station (tests/sim/test_sim_link.py) sends what MAVSDK never would.
"""

from __future__ import annotations

import math
import socket

import pytest
from pymavlink.dialects.v20 import common as mavlink

from sim import SimSettings, running
from sim.mavlink_link import MAX_PEERS, PEER_TIMEOUT_S, MavlinkLink
from sim.vehicle import SimulatedVehicle, VehicleConfig

from .test_sim_link import RawStation

HOME_ALT = 489.4
NAN = math.nan


@pytest.fixture
def station(port):
    s = RawStation(port)
    yield s
    s.close()


def flying(sim) -> None:
    sim.call(lambda: sim.vehicles[0].place_in_air(0.0, 0.0, 5.0))


def alive_and_near_home(station: RawStation, sim) -> None:
    """Heartbeats keep coming, the thread runs, the vehicle is where it was."""
    station.wait("HEARTBEAT", 5.0)
    station.wait("GLOBAL_POSITION_INT", 5.0)
    assert sim._thread is not None and sim._thread.is_alive()
    north, east, down = sim.vehicles[0].state.position
    assert math.hypot(north, east) < 5.0 and -10.0 < down < 1.0


# (command, params 1-7): every one names a field out of range for the vehicle or for MAVLink.
HOSTILE_COMMANDS = [
    ("orbit at latitude 300", 34, (5.0, 1.0, 0, NAN, 300.0, 8.5455942, HOME_ALT + 5)),
    ("orbit at longitude -500", 34, (5.0, 1.0, 0, NAN, 47.3977434, -500.0, HOME_ALT + 5)),
    ("orbit 200 km away", 34, (5.0, 1.0, 0, NAN, 49.2, 8.5455942, HOME_ALT + 5)),
    ("orbit at 1e30 m", 34, (5.0, 1.0, 0, NAN, NAN, NAN, 1e30)),
    ("orbit at speed 1e30", 34, (5.0, 1e30, 0, NAN, NAN, NAN, NAN)),
    ("goto latitude -91", 192, (-1, 0, 0, NAN, -91.0, 8.5, HOME_ALT)),
    ("goto at yaw 1e30", 192, (-1, 0, 0, 1e30, NAN, NAN, NAN)),
    ("goto 1e30 m up", 192, (-1, 0, 0, NAN, NAN, NAN, 1e30)),
    ("take off to 1e30 m", 22, (NAN, NAN, NAN, NAN, NAN, NAN, 1e30)),
    ("arm with NaN", 400, (NAN, 0, 0, 0, 0, 0, 0)),
    ("arm with 7", 400, (7.0, 0, 0, 0, 0, 0, 0)),
    ("home at latitude 95", 179, (0, 0, 0, 0, 95.0, 8.5, HOME_ALT)),
    ("mode 1e30", 176, (129, 1e30, 0, 0, 0, 0, 0)),
    ("message interval for id 1e12", 511, (1e12, 1000, 0, 0, 0, 0, 0)),
    ("request message -5", 512, (-5, 0, 0, 0, 0, 0, 0)),
    ("speed -1e30", 178, (1, -1e30, -1, 0, 0, 0, 0)),
]


@pytest.mark.parametrize(
    ("what", "command", "params"), HOSTILE_COMMANDS, ids=[h[0] for h in HOSTILE_COMMANDS]
)
def test_out_of_range_command_fields_are_denied_and_the_vehicle_flies_on(
    port, station, what, command, params
):
    with running(SimSettings(base_port=port, speed=4.0, estimator_ready_s=0.3)) as sim:
        station.wait("HEARTBEAT")
        flying(sim)
        result = station.command(command, *params)
        assert result in (mavlink.MAV_RESULT_DENIED, mavlink.MAV_RESULT_UNSUPPORTED), what
        station.receive(1.0)  # a second of telemetry: an orbit status would be sent by now
        alive_and_near_home(station, sim)
        assert sim.links[0].send_errors == 0


def test_out_of_range_setpoints_and_parameters_are_dropped(port, station):
    with running(SimSettings(base_port=port, speed=4.0, estimator_ready_s=0.3)) as sim:
        station.wait("HEARTBEAT")
        flying(sim)
        link = sim.links[0]
        position_only = 0b110111111000
        station.mav.set_position_target_local_ned_send(
            0, 1, 1, 1, position_only, 1e30, 0, -5, *([0.0] * 8)
        )
        station.mav.set_position_target_local_ned_send(
            0, 1, 1, 1, 0b110111000111, 0, 0, 0, 1e9, 0, 0, *([0.0] * 5)
        )
        station.mav.set_position_target_global_int_send(
            0,
            1,
            1,
            mavlink.MAV_FRAME_GLOBAL_INT,
            position_only,
            2_000_000_000,
            0,
            500.0,
            *([0.0] * 8),
        )
        station.receive(0.5)
        assert link.dropped_messages >= 3
        before = sim.vehicles[0].autopilot.config.takeoff_altitude
        station.mav.param_set_send(1, 1, b"MIS_TAKEOFF_ALT", 1e30, 9)
        answer = station.wait("PARAM_VALUE", 5.0, lambda m: m.param_id == "MIS_TAKEOFF_ALT")
        assert answer.param_value == pytest.approx(before)  # refused: the old value comes back
        assert sim.vehicles[0].autopilot.config.takeoff_altitude == before
        # Offboard with nothing usable: denied, the vehicle holds.
        assert station.command(176, 129, 6, 0) == mavlink.MAV_RESULT_DENIED
        alive_and_near_home(station, sim)


def test_one_message_that_cannot_be_encoded_never_stops_the_vehicle(port, station):
    """The truth put 30,000 km north (no command can do that any more): its latitude does
    not fit GLOBAL_POSITION_INT's int32. That message fails, counted; the rest go on."""
    with running(SimSettings(base_port=port, speed=4.0, estimator_ready_s=0.3)) as sim:
        station.wait("HEARTBEAT")
        sim.call(lambda: sim.vehicles[0].place_in_air(3.0e7, 0.0, 5.0))
        station.receive(1.5)
        assert sim.links[0].send_errors > 0
        station.wait("HEARTBEAT", 5.0)
        station.wait("ATTITUDE", 5.0)
        assert sim._thread is not None and sim._thread.is_alive()
        assert station.command(400, 1.0) in (mavlink.MAV_RESULT_ACCEPTED, mavlink.MAV_RESULT_DENIED)


def test_peers_are_capped_and_forgotten_when_they_stop_talking():
    vehicle = SimulatedVehicle(VehicleConfig())
    link = MavlinkLink(vehicle, ("127.0.0.1", 9), bind=("127.0.0.1", 0))
    senders = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(3 * MAX_PEERS)]
    for sender in senders:
        sender.bind(("127.0.0.1", 0))
    try:
        heartbeat = mavlink.MAVLink(None, srcSystem=245, srcComponent=190)
        packet = heartbeat.heartbeat_encode(mavlink.MAV_TYPE_GCS, 0, 0, 0, 0).pack(heartbeat)
        wall = 100.0
        for sender in senders:
            sender.sendto(packet, ("127.0.0.1", link.local_port))
        _poll_all(link, wall, len(senders))
        assert len(link.peers) == MAX_PEERS + 1  # the configured target, and the newest others
        newest = senders[-1].getsockname()
        assert ("127.0.0.1", 9) in link.peers and newest in link.peers
        senders[0].sendto(packet, ("127.0.0.1", link.local_port))  # one keeps talking
        _poll_all(link, wall + PEER_TIMEOUT_S / 2, 1)
        _poll_all(link, wall + PEER_TIMEOUT_S + 1.0, 0)
        assert link.peers == [("127.0.0.1", 9), senders[0].getsockname()]
    finally:
        for sender in senders:
            sender.close()
        link.close()


def _poll_all(link: MavlinkLink, wall: float, expected: int) -> None:
    """Poll until ``expected`` datagrams have been read (they are on loopback already)."""
    import time

    handled, deadline = 0, time.monotonic() + 5.0
    while handled < expected and time.monotonic() < deadline:
        handled += link.poll(wall)
    link.poll(wall)
    assert handled >= expected
