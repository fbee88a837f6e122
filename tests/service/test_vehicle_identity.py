"""A vehicle that cannot be faked (issue 19, finding 4), against the simulator and a spoofer
that is a real local process sending real MAVLink (pymavlink over UDP).

Before: a heartbeat as system 2 sent before the simulator started made the service connect
to it and send the land there; a spoofer as system 1 sending positions 1 km north during a
flight made ``GET /drone`` alternate real and fake, and the stop became a reposition to the
fake position (the real vehicle accelerated to 4.9 m/s past the 60 m geofence).
"""

from __future__ import annotations

import asyncio
import math
import socket
import threading
import time

import pytest
from pymavlink.dialects.v20 import common as mavlink

from service.drone import Drone, DroneSettings
from service.types import Intent
from service.vehicle_link import PlausibleTrack, VehicleIdentity
from sim import SimSettings, running
from sim.testing import free_udp_port
from sim.vehicle import PX4_HOME

pytestmark = pytest.mark.asyncio
KEY = bytes(range(32))


class Spoofer:
    """A local process posing as a vehicle: heartbeats (and positions) to the service's port,
    from its own socket; it records every command it is sent."""

    def __init__(self, port: int, sysid: int, position_north_m: float | None = None):
        self.port, self.sysid, self.north = port, sysid, position_north_m
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.05)
        self.mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=1)
        self.commands: list[int] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def __enter__(self) -> Spoofer:
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join(2)
        self.sock.close()

    def _send(self, msg) -> None:
        try:
            self.sock.sendto(msg.pack(self.mav), ("127.0.0.1", self.port))
        except OSError:
            pass
        self.mav.seq = (self.mav.seq + 1) % 256

    def _run(self) -> None:
        parser = mavlink.MAVLink(None)
        parser.robust_parsing = True
        next_beat = 0.0
        lat0, lon0, alt0 = PX4_HOME
        while not self._stop.is_set():
            now = time.monotonic()
            if now >= next_beat:
                next_beat = now + 0.5
                self._send(self.mav.heartbeat_encode(
                    mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_PX4, 0x9D, 0, 4))  # fmt: skip
            if self.north is not None:
                lat = int((lat0 + self.north / 111_132.0) * 1e7)
                self._send(self.mav.global_position_int_encode(
                    int(now * 1000) % 2**32, lat, int(lon0 * 1e7), int((alt0 + 5) * 1000),
                    5000, 0, 0, 0, 0))  # fmt: skip
                self._send(self.mav.local_position_ned_encode(
                    int(now * 1000) % 2**32, self.north, 0.0, -5.0, 40.0, 0.0, 0.0))  # fmt: skip
            try:
                data, _ = self.sock.recvfrom(65535)
            except (TimeoutError, OSError):
                continue
            for msg in parser.parse_buffer(data) or []:
                if msg.get_type() == "COMMAND_LONG":
                    self.commands.append(msg.command)
            time.sleep(0.01)


async def until(predicate, timeout: float) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        await asyncio.sleep(0.05)
    return bool(predicate())


async def test_a_heartbeat_of_another_system_before_the_vehicle_is_never_flown():
    port = free_udp_port()
    drone = Drone(f"udpin://127.0.0.1:{port}", DroneSettings(action_timeout_s=30.0))
    await drone.start()
    try:
        with Spoofer(port, sysid=2) as spoofer:
            await asyncio.sleep(1.5)  # the spoofer is heard first
            assert not drone.state.connected
            with running(SimSettings(base_port=port, speed=4.0, estimator_ready_s=0.5)) as sim:
                assert await until(lambda: drone.state.connected, 15)
                sim.call(lambda: sim.vehicles[0].place_in_air(0.0, 0.0, 5.0))
                assert await until(lambda: drone.state.in_air, 15)
                drone.request(Intent("land", source="test"))
                assert await until(lambda: sim.vehicles[0].autopilot.mode.name == "LAND", 10)
            assert mavlink.MAV_CMD_NAV_LAND not in spoofer.commands
            assert drone.state.vehicle.startswith("system 1 component 1")
            assert drone._link.gate.refused["other system"] > 0
    finally:
        await drone.close()


async def test_a_spoofer_as_the_same_system_never_moves_the_stop():
    """System 1 from another address, positions 1 km north, while the vehicle flies north."""
    port = free_udp_port()
    with running(SimSettings(base_port=port, speed=2.0, estimator_ready_s=0.5)) as sim:
        drone = Drone(f"udpin://127.0.0.1:{port}", DroneSettings(action_timeout_s=30.0))
        await drone.start()
        try:
            assert await until(lambda: drone.state.connected and drone.state.home, 15)
            sim.call(lambda: sim.vehicles[0].place_in_air(0.0, 0.0, 5.0))
            sim.call(lambda: sim.vehicles[0].autopilot.reposition(40.0, 0.0, -5.0, 4.5))
            assert await until(lambda: sim.vehicles[0].state.velocity[0] > 2.0, 15)
            seen_north = []
            with Spoofer(port, sysid=1, position_north_m=1000.0):
                for _ in range(20):
                    await asyncio.sleep(0.05)
                    if drone.state.field_ned is not None:
                        seen_north.append(drone.state.field_ned[0])
                drone.request(Intent("stop", source="test"))
                assert await until(lambda: math.hypot(*sim.vehicles[0].state.velocity) < 0.3, 20)
                stopped_at = sim.vehicles[0].state.position[0]
                await asyncio.sleep(2.0)
            assert max(seen_north) < 60.0  # never the fake 1 km
            assert stopped_at < 40.0 and sim.vehicles[0].state.position[0] < 40.0
            assert drone.commands[-1].result == "ok"
            assert drone._link.gate.refused["other address"] > 0
            assert drone.state.refused_messages > 0
        finally:
            await drone.close()


async def test_signed_both_ways_and_an_unsigned_vehicle_is_refused():
    port = free_udp_port()
    signed = DroneSettings(identity=VehicleIdentity(signing_key=KEY), action_timeout_s=30.0)
    # A vehicle without the key: its messages are refused, the service never connects.
    with running(SimSettings(base_port=port, speed=4.0, estimator_ready_s=0.5)):
        drone = Drone(f"udpin://127.0.0.1:{port}", signed)
        await drone.start()
        try:
            assert not await until(lambda: drone.state.connected, 4)
            assert drone._link.gate.refused["unsigned"] > 0
        finally:
            await drone.close()
    # The same key on both sides: it flies, and the vehicle refused nothing of ours.
    with running(SimSettings(base_port=port, speed=4.0, estimator_ready_s=0.5,
                             signing_key=KEY)) as sim:  # fmt: skip
        drone = Drone(f"udpin://127.0.0.1:{port}", signed)
        await drone.start()
        try:
            assert await until(lambda: drone.state.connected and drone.state.health_ok, 15)
            drone.request(Intent("take_off", source="test", height_m=3.0))
            assert await until(lambda: (drone.state.relative_altitude_m or 0) > 2.5, 30)
            assert sim.links[0].unsigned_refused == 0
            assert drone.state.vehicle.endswith("(signed)")
        finally:
            await drone.close()


async def test_the_vehicle_is_told_to_hold_then_land_if_it_loses_the_service():
    port = free_udp_port()
    with running(SimSettings(base_port=port, speed=4.0, estimator_ready_s=0.5)) as sim:
        drone = Drone(f"udpin://127.0.0.1:{port}", DroneSettings(link_loss=("land", 5, 0.0)))
        await drone.start()
        try:
            assert await until(lambda: "after" in drone.state.link_loss_failsafe, 20)
            config = sim.vehicles[0].autopilot.config
            assert (config.gcs_loss_action, config.gcs_loss_timeout_s) == ("land", 5.0)
            assert drone.state.link_loss_failsafe == "land after 5 s without us"
        finally:
            await drone.close()


async def test_a_position_no_vehicle_can_reach_is_refused_until_it_stays():
    track = PlausibleTrack()
    assert track.accept(0.0, 0.0)
    assert track.accept(2.0, 0.1)  # 20 m/s: possible
    assert not track.accept(1000.0, 0.2)  # 1 km in 0.1 s
    assert track.accept(3.0, 0.3)  # the real one goes on
    assert not track.accept(1000.0, 0.4) and not track.accept(math.nan, 0.5)
    assert not track.accept(1000.0, 3.3)
    assert track.accept(1000.0, 3.5)  # refused for 3 s on end: the estimator was reset
    assert track.refused == 4
