"""The service's MAVLink socket to the vehicle: one vehicle, locked on, signed when keyed.

MAVSDK (4.x) neither signs MAVLink nor lets the service choose which system it listens to:
``add_any_connection("udpin://...")`` takes any datagram from anyone, and a local process
could be the vehicle (issue 19, finding 4: a heartbeat as system 2 before the simulator and
the service sent the land there; a spoofer as system 1 sending positions 1 km north made the
stop a reposition to the fake point, and the real vehicle flew on past the geofence). So
the service owns the UDP socket itself and hands MAVSDK only what passes here, through
MAVSDK's ``raw://`` connection (``pass_received_raw_bytes`` in, ``subscribe_raw_bytes_to_be_sent``
out). Every message that comes in is parsed (pymavlink, robust) and:

* **Locked on to one vehicle.** A HEARTBEAT of an autopilot (not a ground station, autopilot
  field set) whose system and component id match the configured ones (system 1, PX4's and
  ArduPilot's, unless configured; any component) makes it a candidate; the gate asks it for
  its AUTOPILOT_VERSION (a COMMAND_LONG) and the first candidate that answers from the same
  address (its COMMAND_ACK, whatever the result) locks the gate on to that (system,
  component) *and* that address: something that only sends heartbeats is never the
  vehicle. From then on, only that source's messages reach MAVSDK; anything else (another
  system id, the same id from another address) is refused and counted by kind
  (:attr:`VehicleGate.refused`). A vehicle that restarts on a new port is taken back when
  its old address has been silent for :data:`RELOCK_S` (its heartbeat from the new one).
* **Signed** (MAVLink 2, :mod:`contract.signing`) when a key is configured: what MAVSDK sends is
  re-signed here, and what comes in must carry a good signature (unsigned, wrongly signed and
  replayed messages are refused), unless ``accept_unsigned`` (an autopilot that signs
  nothing, as the PX4 SITL measured here: it accepts our signed messages, it signs none of
  its own). Without a key, anyone who can reach the port can still pose as the vehicle
  before it is heard, or beside it from the same address (settings: ``vehicle_network_trusted``).

URLs: ``udpin://HOST:PORT`` (listen; answer whoever the vehicle turns out to be) and
``udpout://HOST:PORT`` (send there; the vehicle answers). ``udp://`` is ``udpin``.
"""

from __future__ import annotations

import logging
import socket
import threading
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from urllib.parse import urlsplit

from pymavlink.dialects.v20 import all as mavlink

from contract.signing import sign

log = logging.getLogger(__name__)

RELOCK_S = 3.0
"""Seconds the locked address must be silent before the same vehicle is taken from another
(MAVSDK itself calls a link lost after ~3 s without a heartbeat)."""
GCS_TYPES = {mavlink.MAV_TYPE_GCS, mavlink.MAV_TYPE_ONBOARD_CONTROLLER}
OWN_ID = (245, 190)  # the gate's own messages (the challenge) come from MAVSDK's ids
CHALLENGE_S = 1.0  # how soon a candidate that has not answered is asked again
MAX_CANDIDATES = 16


@dataclass(frozen=True)
class Endpoint:
    """Where the gate's socket binds and, for ``udpout``, where it sends."""

    listen: bool
    host: str
    port: int

    @classmethod
    def of(cls, url: str) -> Endpoint:
        parts = urlsplit(url)
        if parts.scheme not in ("udpin", "udp", "udpout") or parts.port is None:
            raise ValueError(f"{url!r} is not udpin://HOST:PORT or udpout://HOST:PORT")
        return cls(parts.scheme != "udpout", parts.hostname or "0.0.0.0", parts.port)


def gated(url: str) -> bool:
    """Whether ``url`` is one the gate serves (UDP); others go to MAVSDK directly."""
    return urlsplit(url).scheme in ("udpin", "udp", "udpout")


class VehicleGate:
    """The vehicle's UDP socket between MAVSDK and the network (module docstring).

    Parameters
    ----------
    url : str
        ``udpin://HOST:PORT`` or ``udpout://HOST:PORT``.
    system_id, component_id : int, optional
        The vehicle's (system default 1; component default: any).
    signing_key : bytes, optional
        MAVLink 2 signing key (32 bytes).
    accept_unsigned : bool
        With a key, still let the vehicle's unsigned messages in (ours are signed anyway).
    """

    def __init__(
        self,
        url: str,
        system_id: int | None = None,
        component_id: int | None = None,
        signing_key: bytes | None = None,
        accept_unsigned: bool = False,
    ):
        self.endpoint = Endpoint.of(url)
        self.system_id = 1 if system_id is None else system_id
        self.component_id = component_id
        self.signing_key = signing_key
        self.refused: Counter[str] = Counter()
        self.vehicle: tuple[int, int] | None = None  # (system, component) locked on to
        self.address: tuple[str, int] | None = None  # where the vehicle's messages come from
        self.last_heard = 0.0
        self._in = mavlink.MAVLink(None)
        self._in.robust_parsing = True
        self._out = mavlink.MAVLink(None)  # re-signs MAVSDK's messages
        self._decode = mavlink.MAVLink(None)
        self._decode.robust_parsing = True
        if signing_key is not None:
            unsigned = (lambda _mav, _msg_id: True) if accept_unsigned else None
            sign(self._in, signing_key, allow_unsigned=unsigned)
            sign(self._out, signing_key, link_id=1)
        self._out_lock = threading.Lock()
        self._sock: socket.socket | None = None
        self._thread: threading.Thread | None = None
        self._stop = threading.Event()
        self._deliver: Callable[[bytes], None] | None = None
        self._warned: set[tuple] = set()
        self._asked: dict[tuple, float] = {}  # (source, address) -> when it was challenged
        self._own = mavlink.MAVLink(None, srcSystem=OWN_ID[0], srcComponent=OWN_ID[1])
        if signing_key is not None:
            sign(self._own, signing_key, link_id=2)

    @property
    def remote(self) -> tuple[str, int] | None:
        """Where MAVSDK's messages go: the locked vehicle's address, or the ``udpout`` one."""
        if self.address is not None:
            return self.address
        if not self.endpoint.listen:
            return (self.endpoint.host, self.endpoint.port)
        return None

    def start(self, deliver: Callable[[bytes], None]) -> None:
        """Bind the socket and start reading; ``deliver(bytes)`` gets what may reach MAVSDK.

        Raises
        ------
        ConnectionError
            If the socket cannot be bound (port in use, bad address).
        """
        self._deliver = deliver
        sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            if self.endpoint.listen:
                sock.bind((self.endpoint.host, self.endpoint.port))
            else:
                sock.bind(("0.0.0.0", 0))
        except OSError as error:
            sock.close()
            where = f"{self.endpoint.host}:{self.endpoint.port}"
            raise ConnectionError(f"cannot listen for the vehicle on {where}: {error}") from error
        sock.settimeout(0.2)
        self._sock = sock
        self._thread = threading.Thread(target=self._read, name="vehicle-gate", daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(2.0)
        if self._sock is not None:
            self._sock.close()
            self._sock = None

    # -- out: MAVSDK -> vehicle ------------------------------------------------------------------

    def send(self, data: bytes) -> None:
        """MAVSDK's bytes (any thread): re-signed if keyed, to the vehicle once it is known."""
        remote, sock = self.remote, self._sock
        if remote is None or sock is None:
            return  # nobody to send to yet (udpin before the vehicle has been heard)
        if self.signing_key is not None:
            with self._out_lock:
                data = self._resign(data)
            if not data:
                return
        try:
            sock.sendto(data, remote)
        except OSError:  # the vehicle not listening yet, or the network down: MAVSDK retries
            pass

    def _resign(self, data: bytes) -> bytes:
        out = b""
        for msg in self._decode.parse_buffer(data) or []:
            if msg.get_type() == "BAD_DATA":
                self.refused["unsendable"] += 1  # not a message this dialect can sign
                continue
            self._out.srcSystem, self._out.srcComponent = (
                msg.get_srcSystem(),
                msg.get_srcComponent(),
            )
            self._out.seq = msg.get_seq()
            out += msg.pack(self._out)
        return out

    # -- in: vehicle -> MAVSDK -------------------------------------------------------------------

    def _read(self) -> None:
        assert self._sock is not None
        while not self._stop.is_set():
            try:
                data, address = self._sock.recvfrom(65535)
            except TimeoutError:
                continue
            except OSError:
                if self._stop.is_set():
                    return
                continue
            try:
                self.receive(data, address)
            except Exception:  # one bad datagram must never end the vehicle's link
                self.refused["error"] += 1
                log.exception("vehicle gate: datagram from %s", address)

    def receive(self, data: bytes, address: tuple[str, int], now: float | None = None) -> int:
        """Check one datagram's messages; deliver those of the locked vehicle. Returns how
        many were delivered."""
        now = time.monotonic() if now is None else now
        delivered = 0
        for msg in self._in.parse_buffer(data) or []:
            if msg.get_type() == "BAD_DATA":
                reason = str(getattr(msg, "reason", ""))
                self.refused["unsigned" if "signature" in reason else "malformed"] += 1
                continue
            kind = self._judge(msg, address, now)
            if kind:
                self.refused[kind] += 1
                self._warn(kind, msg, address)
                continue
            self.last_heard = now
            if self._deliver is not None:
                self._deliver(bytes(msg.get_msgbuf()))
            delivered += 1
        return delivered

    def _judge(self, msg, address: tuple[str, int], now: float) -> str:
        """Why ``msg`` from ``address`` may not reach MAVSDK (``""``: it may)."""
        source = (msg.get_srcSystem(), msg.get_srcComponent())
        if self.vehicle is None:
            candidate = (source, address)
            if self._is_vehicle_heartbeat(msg):
                self._challenge(candidate, now)
            elif candidate in self._asked and self._answers(msg):
                self.vehicle, self.address, self.last_heard = source, address, now
                self._asked.clear()
                log.info("vehicle gate: locked on to system %d component %d at %s:%d",
                         *source, *address)  # fmt: skip
            return "before lock"
        if source != self.vehicle:
            return "other system"
        was = self.address
        if was is not None and address != was:
            silent = now - self.last_heard > RELOCK_S
            if silent and msg.get_type() == "HEARTBEAT":
                log.warning("vehicle gate: system %d component %d now at %s:%d (was %s:%d)",
                            *source, *address, *was)  # fmt: skip
                self.address = address
                return ""
            return "other address"
        return ""

    def _challenge(self, candidate: tuple, now: float) -> None:
        """Ask a candidate vehicle for its AUTOPILOT_VERSION (at most once a second each)."""
        if now - self._asked.get(candidate, -CHALLENGE_S) < CHALLENGE_S:
            return
        if candidate not in self._asked and len(self._asked) >= MAX_CANDIDATES:
            return  # a flood of candidates: the ones already asked go first
        self._asked[candidate] = now
        (system, component), address = candidate
        request = self._own.command_long_encode(
            system, component, mavlink.MAV_CMD_REQUEST_MESSAGE, 0,
            mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0,
        )  # fmt: skip
        with self._out_lock:
            data = request.pack(self._own)
            self._own.seq = (self._own.seq + 1) % 256
        if self._sock is not None:
            try:
                self._sock.sendto(data, address)
            except OSError:
                pass

    @staticmethod
    def _answers(msg) -> bool:
        if msg.get_type() == "AUTOPILOT_VERSION":
            return True
        return (
            msg.get_type() == "COMMAND_ACK"
            and msg.command == mavlink.MAV_CMD_REQUEST_MESSAGE
            and (msg.target_system, msg.target_component) in ((0, 0), OWN_ID)
        )

    def _is_vehicle_heartbeat(self, msg) -> bool:
        if msg.get_type() != "HEARTBEAT" or msg.type in GCS_TYPES:
            return False
        if msg.autopilot == mavlink.MAV_AUTOPILOT_INVALID:
            return False
        if self.system_id is not None and msg.get_srcSystem() != self.system_id:
            return False
        return self.component_id is None or msg.get_srcComponent() == self.component_id

    def _warn(self, kind: str, msg, address: tuple[str, int]) -> None:
        key = (kind, msg.get_srcSystem(), msg.get_srcComponent(), address)
        if kind != "before lock" and key not in self._warned and len(self._warned) < 100:
            self._warned.add(key)
            log.warning("vehicle gate: refused %s from system %d component %d at %s:%d (%s)",
                        msg.get_type(), *key[1:3], *address, kind)  # fmt: skip
