"""MAVLink fuzzing: seeded random datagrams into a hovering simulated vehicle.

Every message type of the common dialect, with every field random over its wire type (NaN,
infinities and 1e38 for floats, extremes for integers), addressed to this vehicle or to
any; commands with random ids and parameters (those that fly the vehicle somewhere, land
it or stop its motors excepted: they are the range checks' job, tests/sim/test_sim_hostile.py);
and raw garbage. Sent in batches, each read before the next (loopback UDP drops a burst),
so every well-formed message is counted once. The vehicle must keep its link, keep
answering and keep hovering where it was. ~15 s.
"""

from __future__ import annotations

import math
import time

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from sim import SimSettings, running

from .test_sim_link import RawStation

SEED = 7
MESSAGES = 3000
GARBAGE = 300
BATCH = 50
# Commands that move the vehicle or stop its motors: excluded from random commands.
FLIES = {176, 179, 185, 192, 400, 300, 20000}
INTEGER = {
    "uint8_t": (0, 2**8 - 1),
    "int8_t": (-(2**7), 2**7 - 1),
    "uint16_t": (0, 2**16 - 1),
    "int16_t": (-(2**15), 2**15 - 1),
    "uint32_t": (0, 2**32 - 1),
    "int32_t": (-(2**31), 2**31 - 1),
    "uint64_t": (0, 2**64 - 1),
    "int64_t": (-(2**63), 2**63 - 1),
}
FLOATS = (math.nan, math.inf, -math.inf, 1e38, -1e38, 0.0, 1e-30)


def _field(rng: np.random.Generator, kind: str):
    if kind in ("float", "double"):
        return float(rng.choice(FLOATS)) if rng.random() < 0.3 else float(rng.normal() * 1e3)
    if kind == "char":
        return bytes(rng.integers(32, 127, int(rng.integers(0, 16)), dtype=np.uint8))
    low, high = INTEGER[kind]
    if rng.random() < 0.3:
        return int(rng.choice([low, high, 0]))
    return int(rng.integers(low, high, endpoint=True, dtype=np.uint64 if low == 0 else np.int64))


def _message(rng: np.random.Generator, classes: list):
    cls = classes[int(rng.integers(len(classes)))]
    values = []
    for name, kind in zip(cls.fieldnames, cls.fieldtypes, strict=True):
        length = cls.array_lengths[cls.ordered_fieldnames.index(name)]
        if kind != "char" and length:
            values.append([_field(rng, kind) for _ in range(length)])
        else:
            values.append(_field(rng, kind))
    message = cls(*values)
    if cls.msgname in ("COMMAND_LONG", "COMMAND_INT"):
        message.command = int(rng.integers(0, 2**16))
        while message.command < 100 or message.command in FLIES:
            message.command = int(rng.integers(0, 2**16))
    if hasattr(message, "target_system") and rng.random() < 0.7:
        message.target_system = int(rng.choice([0, 1]))
    return message


def _sendable(station: RawStation, message) -> bytes | None:
    try:
        return message.pack(station.mav)
    except Exception:  # a random value the message's own packer refuses: not sent
        return None


def test_random_mavlink_never_breaks_a_hovering_vehicle(port):
    rng = np.random.default_rng(SEED)
    classes = [cls for cls in mavlink.mavlink_map.values() if cls.msgname != "BAD_DATA"]
    station = RawStation(port)
    try:
        with running(SimSettings(base_port=port, speed=2.0, estimator_ready_s=0.3)) as sim:
            station.wait("HEARTBEAT")
            sim.call(lambda: sim.vehicles[0].place_in_air(0.0, 0.0, 5.0))
            station.receive(0.5)
            link = sim.links[0]
            before = tuple(sim.vehicles[0].state.position)
            received0, bad0 = link.received, link.bad_packets
            sent = 0
            for _ in range(0, MESSAGES, BATCH):
                for _message_number in range(BATCH):
                    packet = _sendable(station, _message(rng, classes))
                    if packet is not None:
                        station.send_raw(packet)
                        sent += 1
                deadline = time.monotonic() + 10
                while link.received - received0 < sent and time.monotonic() < deadline:
                    station.receive(0.01)  # the vehicle's answers, read as they come
            assert link.received - received0 == sent  # every well-formed message, once
            for _ in range(GARBAGE):
                size = int(rng.integers(1, 600))
                station.send_raw(rng.integers(0, 256, size, dtype=np.uint8).tobytes())
                if rng.random() < 0.2:
                    station.receive(0.01)
            station.receive(1.0)
            assert link.bad_packets > bad0  # (garbage may also parse as unknown messages)
            assert sim._thread is not None and sim._thread.is_alive()
            assert sim.loop_errors == 0 and link.send_errors == 0
            station.wait("HEARTBEAT", 5.0)
            assert station.command(512, mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION) == 0
            state = sim.vehicles[0].state
            assert not state.on_ground and math.dist(state.position, before) < 1.0
            assert sim.vehicles[0].autopilot.armed
    finally:
        station.close()
    assert sent > MESSAGES * 0.9


def test_random_flight_commands_are_answered_and_never_stop_the_loop(port):
    """The commands left out above, with random parameters: they may fly the vehicle
    anywhere the range checks allow, but each is answered and nothing breaks (a DO_ORBIT at
    latitude 300 used to kill the loop)."""
    rng = np.random.default_rng(SEED + 1)
    station = RawStation(port)
    commands = [20, 21, 22, 34, 176, 178, 179, 192, 193, 400]
    try:
        with running(SimSettings(base_port=port, speed=4.0, estimator_ready_s=0.3)) as sim:
            station.wait("HEARTBEAT")
            sim.call(lambda: sim.vehicles[0].place_in_air(0.0, 0.0, 5.0))
            answered = 0
            for _ in range(300):
                command = int(rng.choice(commands))
                params = [_field(rng, "float") for _ in range(7)]
                if rng.random() < 0.5:  # a plausible position around PX4's SITL home
                    params[4:7] = [47.3977 + rng.normal() * 0.01, 8.5456 + rng.normal() * 0.01,
                                   489.4 + rng.normal() * 10]  # fmt: skip
                if rng.random() < 0.5:
                    station.mav.command_long_send(1, 1, command, 0, *params)
                else:
                    x, y = (int(np.clip(p * 1e7, -(2**31), 2**31 - 1)) if math.isfinite(p)
                            else 2**31 - 1 for p in params[4:6])  # fmt: skip
                    station.mav.command_int_send(1, 1, 0, command, 0, 0, *params[:4], x, y,
                                                 params[6])  # fmt: skip
                ack = station.wait("COMMAND_ACK", 5.0, lambda m, c=command: m.command == c)
                answered += ack is not None
            assert answered == 300
            assert sim._thread is not None and sim._thread.is_alive()
            station.receive(1.0)
            assert sim.loop_errors == 0 and sim.links[0].send_errors == 0
            station.wait("HEARTBEAT", 5.0)
    finally:
        station.close()
