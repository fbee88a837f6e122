"""The vehicle's MAVLink link over UDP: telemetry out, commands and setpoints in.

PX4 SITL's convention is kept: the vehicle *sends* to ``127.0.0.1:14540 + i`` (the "offboard
API" port) from a local socket, and answers whoever talks to it. So a ground station or
MAVSDK listens with ``udpin://127.0.0.1:14540``. Any address a valid packet arrives from is
added as a peer and gets the telemetry too (so ``udpout://`` clients aimed at the bind port
work as well), until it has been silent for :data:`PEER_TIMEOUT_S`; at most
:data:`MAX_PEERS` such peers are kept (the least recently heard goes first), so a flood from
many source ports neither grows the list nor multiplies the telemetry sent. The configured
target is always kept.

Everything that comes in is untrusted: bytes go through pymavlink's parser in robust mode
(bad data is counted and dropped), and every handler (:mod:`sim.commands`) runs inside a
guard that counts and drops a message it cannot use. What goes out is
:mod:`sim.telemetry`. This module is only the transport: the socket, its peers, parsing.
"""

from __future__ import annotations

import logging
import socket
import struct
import time

from pymavlink.dialects.v20 import common as mavlink

from contract.signing import sign

from .commands import CommandHandler
from .telemetry import Telemetry
from .vehicle import SimulatedVehicle

log = logging.getLogger(__name__)

INT32_MAX = 2**31 - 1
FORCE_MAGIC = 21196  # MAV_CMD_COMPONENT_ARM_DISARM param2: force / kill
PEER_TIMEOUT_S = 10.0
"""Link seconds after which a peer that has sent nothing valid is forgotten."""
MAX_PEERS = 8
"""Peers kept besides the configured target."""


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
    signing_key : bytes, optional
        MAVLink 2 signing (:mod:`contract.signing`): everything sent is signed, and a message
        that is unsigned or wrongly signed is refused (counted in :attr:`unsigned_refused`),
        as PX4 does once a key is installed. None: no signing, anyone on the network may
        command the vehicle.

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
        signing_key: bytes | None = None,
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
        self.remote = remote
        self._heard: dict[tuple[str, int], float] = {}  # peer -> link time last heard
        self.signing_key = signing_key
        self.mav = mavlink.MAVLink(self, srcSystem=sysid, srcComponent=compid)
        self.mav.robust_parsing = True
        if signing_key is not None:
            sign(self.mav, signing_key)
        self.unsigned_refused = 0
        self.received = 0
        self.cut = False
        """While True the link is down: nothing is sent and what arrives is lost (a radio out
        of range, a cable pulled); the vehicle flies on. For tests of a lost link."""
        self.bad_packets = 0
        self.dropped_messages = 0
        self.send_errors = 0
        """Messages that could not be encoded (a field out of its wire range): counted, not
        sent, and the link goes on with the next one."""
        self.telemetry = Telemetry(self)
        self.commands = CommandHandler(self)

    @property
    def peers(self) -> list[tuple[str, int]]:
        """Where telemetry goes: the configured target, then the peers heard recently."""
        return [self.remote, *(p for p in self._heard if p != self.remote)]

    @property
    def local_port(self) -> int:
        return self.sock.getsockname()[1]

    def close(self) -> None:
        self.sock.close()

    # -- sending -------------------------------------------------------------------------------

    def write(self, data: bytes) -> None:
        """File-like sink for pymavlink: one datagram to every peer."""
        if self.cut:
            return
        for peer in self.peers:
            try:
                self.sock.sendto(data, peer)
            except OSError:  # peer not listening yet (ICMP refused) or unreachable
                pass

    def send_due(self, wall: float) -> None:
        """Stream every telemetry message whose interval has elapsed, and STATUSTEXTs."""
        self.telemetry.send_due(wall)

    # -- receiving -----------------------------------------------------------------------------

    def poll(self, wall: float | None = None) -> int:
        """Read and handle every pending datagram; return how many messages were handled."""
        handled = 0
        now = time.monotonic() if wall is None else wall
        self.vehicle.autopilot.link_now = now
        for peer in [p for p, heard in self._heard.items() if now - heard > PEER_TIMEOUT_S]:
            del self._heard[peer]
        for _ in range(1000):  # bounded: a flood cannot starve the physics
            try:
                data, address = self.sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                break
            except OSError:  # ConnectionRefused from an earlier send to a closed port
                continue
            if self.cut:
                continue  # lost on the way
            try:
                messages = self.mav.parse_buffer(data) or []
            except Exception:
                self.bad_packets += 1
                self.mav = self._fresh_parser()
                continue
            good = False
            for msg in messages:
                if msg.get_type() == "BAD_DATA":
                    if "signature" in str(getattr(msg, "reason", "")):
                        self.unsigned_refused += 1  # unsigned, wrongly signed or replayed
                    else:
                        self.bad_packets += 1
                    continue
                good = True
                handled += 1
                self._handle(msg)
            if good and address != self.remote:
                self._hear(address, now)
        return handled

    def _hear(self, address: tuple[str, int], now: float) -> None:
        self._heard.pop(address, None)  # re-inserted last: the dict is in order of hearing
        if len(self._heard) >= MAX_PEERS:
            del self._heard[next(iter(self._heard))]
        self._heard[address] = now

    def _fresh_parser(self) -> mavlink.MAVLink:
        mav = mavlink.MAVLink(self, srcSystem=self.sysid, srcComponent=self.compid)
        mav.robust_parsing = True
        mav.seq = self.mav.seq
        if self.signing_key is not None:
            sign(mav, self.signing_key)
            mav.signing.timestamp = self.mav.signing.timestamp
            mav.signing.stream_timestamps = self.mav.signing.stream_timestamps  # no replays
        return mav

    def _handle(self, msg) -> None:
        self.received += 1
        handler = self.commands.handlers.get(msg.get_type())
        if handler is None:
            return
        try:
            handler(msg)
        except (ValueError, TypeError, OverflowError, struct.error, ZeroDivisionError) as error:
            # A message with fields we cannot use (NaN where an int is needed...): drop it.
            self.dropped_messages += 1
            log.debug("dropped %s: %s", msg.get_type(), error)
