"""MAVLink 2 signing in the simulator (issue 19, finding 4: any local process could disarm
the simulated vehicle in the air). With a key, the vehicle signs what it sends and refuses
what comes unsigned, signed with another key, or replayed, as PX4 does once a key is set."""

from __future__ import annotations

import os
import time

import pytest
from pymavlink.dialects.v20 import common as mavlink

from contract.signing import parse_key, sign
from sim import SimSettings, running

from .test_sim_link import RawStation

KEY = bytes(range(32))
FORCE = 21196  # MAV_CMD_COMPONENT_ARM_DISARM param2: disarm even in the air


@pytest.fixture
def station(port):
    s = RawStation(port)
    yield s
    s.close()


def signed_station(station: RawStation, key: bytes) -> RawStation:
    sign(station.mav, key, link_id=1)
    return station


def test_unsigned_or_wrongly_signed_commands_are_refused_and_signed_ones_obeyed(station, port):
    with running(SimSettings(base_port=port, speed=2.0, estimator_ready_s=0.3,
                             signing_key=KEY)) as sim:  # fmt: skip
        station.receive(1.0)  # the vehicle's telemetry arrives (signed: this parser checks
        assert station.vehicle is not None  # nothing yet, pymavlink accepts it)
        sim.call(lambda: sim.vehicles[0].place_in_air(0.0, 0.0, 5.0))
        # An unsigned forced disarm, as any local process could send it: no answer, no effect
        station.mav.command_long_send(1, 1, 400, 0, 0.0, FORCE, 0, 0, 0, 0, 0)
        other = mavlink.MAVLink(station, srcSystem=245, srcComponent=190)
        sign(other, os.urandom(32), link_id=2)  # another key
        other.command_long_send(1, 1, 400, 0, 0.0, FORCE, 0, 0, 0, 0, 0)
        acks = [m for m in station.receive(1.0) if m.get_type() == "COMMAND_ACK"]
        assert not acks and sim.vehicles[0].autopilot.armed
        assert sim.links[0].unsigned_refused >= 2
        # Signed with the key: obeyed (a land, the vehicle stays armed on its way down).
        signed_station(station, KEY)
        assert station.command(mavlink.MAV_CMD_NAV_LAND) == mavlink.MAV_RESULT_ACCEPTED
        assert sim.vehicles[0].autopilot.mode.name == "LAND"


def test_a_replayed_signed_command_is_refused(station, port):
    with running(SimSettings(base_port=port, speed=2.0, estimator_ready_s=0.3,
                             signing_key=KEY)) as sim:  # fmt: skip
        station.receive(1.0)
        sim.call(lambda: sim.vehicles[0].place_in_air(0.0, 0.0, 5.0))
        signed_station(station, KEY)
        captured: list[bytes] = []
        real_send = station.send_raw
        station.send_raw = lambda data: (captured.append(data), real_send(data))  # type: ignore
        assert station.command(mavlink.MAV_CMD_NAV_LAND) == mavlink.MAV_RESULT_ACCEPTED
        # Back to Hold (DO_SET_MODE, custom AUTO.LOITER; DO_PAUSE_CONTINUE is UNSUPPORTED, as
        # on PX4 SITL)
        hold = (mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4, 3)
        assert station.command(mavlink.MAV_CMD_DO_SET_MODE, *hold) == mavlink.MAV_RESULT_ACCEPTED
        refused = sim.links[0].unsigned_refused
        real_send(captured[0])  # the land again, byte for byte
        station.receive(0.5)
        assert sim.vehicles[0].autopilot.mode.name == "HOLD"
        assert sim.links[0].unsigned_refused == refused + 1


def test_the_vehicles_messages_are_signed(station, port):
    with running(SimSettings(base_port=port, estimator_ready_s=0.3, signing_key=KEY)):
        checker = mavlink.MAVLink(None)
        sign(checker, KEY, link_id=3)
        sock = station.sock
        deadline = time.monotonic() + 3
        good = 0
        while time.monotonic() < deadline and good < 5:
            try:
                data, _ = sock.recvfrom(65535)
            except TimeoutError:
                continue
            good += sum(m.get_type() != "BAD_DATA" for m in checker.parse_buffer(data) or [])
        assert good >= 5 and checker.signing.goodsig_count >= 5
        assert checker.signing.badsig_count == 0


def test_a_key_is_64_hex_digits_and_never_echoed():
    assert parse_key("00" * 32) == bytes(32)
    for bad in ("00" * 31, "zz" * 32, "secret-not-hex"):
        with pytest.raises(ValueError) as error:
            parse_key(bad)
        assert bad not in str(error.value)
