"""Issue 19: MAVLink 2 signing against a vehicle, PX4 SITL or the simulator.

Three checks, each printed as a row:

1. **The vehicle with a key**: SETUP_SIGNING (message 256, the key and a timestamp) sent to
   the vehicle's ground-station port, then an unsigned COMMAND_LONG (REQUEST_MESSAGE
   AUTOPILOT_VERSION): is it still answered? (A vehicle that signs refuses it.)
2. **The service refusing an unsigned vehicle**: the drone adapter with the key and
   ``accept_unsigned`` off, 10 s: connected, and what the gate refused.
3. **The service signing to a vehicle that signs nothing**: the key with ``accept_unsigned``
   on; take off to 3 m and land: does the vehicle obey signed commands?

Run in the vehicle's network namespace (PX4 already running there, ``docs/px4-sitl.md``)::

    ip netns exec px4ns19 .venv/bin/python -m bench.signing_check --vehicle px4
    python -m bench.signing_check --vehicle sim   # the simulator, keyed (it signs)
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import os
import socket
import time

from pymavlink.dialects.v20 import common as mavlink

from contract.signing import now_stamp

COMMAND = "python -m bench.signing_check"
KEY = bytes.fromhex("5a" * 32)


def _answered_unsigned(gcs_port: int, key: bytes) -> tuple[bool, bool]:
    """(answered before SETUP_SIGNING, answered after) an unsigned command on ``gcs_port``."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(0.2)
    mav = mavlink.MAVLink(None, srcSystem=246, srcComponent=190)
    parser = mavlink.MAVLink(None)
    parser.robust_parsing = True

    def send(msg) -> None:
        sock.sendto(msg.pack(mav), ("127.0.0.1", gcs_port))
        mav.seq = (mav.seq + 1) % 256

    def ask() -> bool:
        version = mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION
        ask_for = mav.command_long_encode(1, 1, 512, 0, version, 0, 0, 0, 0, 0, 0)
        send(ask_for)
        deadline = time.monotonic() + 3.0
        while time.monotonic() < deadline:
            try:
                data, _ = sock.recvfrom(65535)
            except (TimeoutError, OSError):
                continue
            for msg in parser.parse_buffer(data) or []:
                if msg.get_type() == "COMMAND_ACK" and msg.command == 512:
                    return True
        return False

    try:
        send(mav.heartbeat_encode(mavlink.MAV_TYPE_GCS, mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0))
        before = ask()
        send(mav.setup_signing_encode(1, 1, list(key), now_stamp()))
        time.sleep(0.5)
        after = ask()
        send(mav.setup_signing_encode(1, 1, [0] * 32, 0))  # all zero: signing off again
        return before, after
    finally:
        sock.close()


async def _service(url: str, accept_unsigned: bool, fly: bool) -> dict:
    from service.drone import Drone, DroneSettings
    from service.types import Intent
    from service.vehicle_link import VehicleIdentity

    identity = VehicleIdentity(signing_key=KEY, accept_unsigned=accept_unsigned)
    drone = Drone(url, DroneSettings(identity=identity, action_timeout_s=60.0))
    await drone.start()
    result: dict = {}
    try:
        deadline = time.monotonic() + (60.0 if fly else 10.0)
        while time.monotonic() < deadline and not (drone.state.connected and drone.state.health_ok):
            await asyncio.sleep(0.1)
        result["connected"] = drone.state.connected
        result["refused"] = dict(drone._link.gate.refused) if drone._link.gate else {}
        if fly and drone.state.connected:
            for intent in (Intent("take_off", "check", height_m=3.0), Intent("land", "check")):
                drone.request(intent)
                while not any(c.intent is intent for c in drone.commands):
                    await asyncio.sleep(0.1)
                record = next(c for c in drone.commands if c.intent is intent)
                result[intent.action.value] = f"{record.result} ({record.duration_s:.1f} s)"
    finally:
        await drone.close()
    return result


def measure(vehicle: str) -> list[dict]:
    rows = []
    command = f"{COMMAND} --vehicle {vehicle}"
    with contextlib.ExitStack() as stack:
        if vehicle == "sim":
            from sim import SimSettings, running
            from sim.testing import free_udp_port

            port = free_udp_port()
            sim = stack.enter_context(
                running(SimSettings(base_port=port, estimator_ready_s=0.5, signing_key=KEY))
            )
            gcs_port = sim.links[0].local_port
            url = f"udpin://127.0.0.1:{port}"
        else:
            gcs_port, url = 18570, "udpin://127.0.0.1:14540"
        before, after = _answered_unsigned(gcs_port, os.urandom(32) if vehicle == "px4" else KEY)
        keyed = " (keyed from the start)" if vehicle == "sim" else ""

        def row(quantity: str, value: str) -> None:
            rows.append({"quantity": f"{vehicle}: {quantity}", "value": value, "unit": "",
                         "command": command})  # fmt: skip

        row(f"an unsigned command answered before / after SETUP_SIGNING{keyed}",
            f"{before} / {after}")  # fmt: skip
        refused = asyncio.run(_service(url, accept_unsigned=False, fly=False))
        row("the service (key, unsigned refused): connected; what its gate refused in 10 s",
            f"{refused['connected']}; {refused['refused']}")  # fmt: skip
        flown = asyncio.run(_service(url, accept_unsigned=True, fly=True))
        row("the service signing (the vehicle's unsigned let in): take-off, land",
            f"{flown.get('take_off')}, {flown.get('land')}")  # fmt: skip
    return rows


if __name__ == "__main__":
    from bench import table

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--vehicle", choices=("px4", "sim"), default="sim")
    print(table(measure(parser.parse_args().vehicle)), flush=True)
