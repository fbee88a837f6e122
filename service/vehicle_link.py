"""The MAVSDK plumbing under the drone adapter: the link, its telemetry, one call at a time.

:class:`VehicleLink` owns the ``mavsdk`` objects (style rule 4: nothing else in the service
touches them) and offers three things to :mod:`service.drone`:

* :attr:`VehicleLink.state`, a :class:`~service.types.DroneState` kept current by one task
  per telemetry stream (MAVSDK's async generators), plus the raw global position and NED
  velocity the actions need;
* :meth:`VehicleLink.call`: one action-plugin call, serialised with the others behind a lock
  and shielded from cancellation. MAVSDK 4 (the ctypes binding of the C++ core) blocks in
  its action calls, in executor threads: a cancelled caller leaves the call running, and
  the lock keeps the next call (a stop's command) behind it, in order;
* :meth:`VehicleLink.wait_until`: poll the state until a condition holds, failing on a lost
  link or a deadline.

The link heals itself: MAVSDK keeps listening on the URL; when the vehicle's heartbeats stop
(MAVSDK notices ~3 s later) ``state.connected`` turns False, and True again when the same
system is heard again.

What comes from the vehicle is checked twice (issue 19, finding 4): UDP links go through
:class:`service.mavlink_gate.VehicleGate` (one vehicle locked on to by system, component
and address; MAVLink 2 signing when keyed), and positions that no vehicle can reach from the
last good one (faster than :data:`MAX_SPEED_M_S`) are refused (:class:`PlausibleTrack`), so
``global_position`` is always the last good one and a stop aims near it
(:meth:`VehicleLink.near_last_good`).

At connect the autopilot's own failsafe for losing the service is set (PX4's ``NAV_DLL_ACT``
and ``COM_DL_LOSS_T``; the simulator speaks them too): if the service dies (SIGKILL) or its
link goes, the vehicle holds, then lands (``docs/safety.md``).
"""

from __future__ import annotations

import asyncio
import json
import logging
import math
import time
from collections import deque
from collections.abc import AsyncIterator, Awaitable, Callable
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any

from .frames import FieldFrame, Geo
from .mavlink_gate import VehicleGate, gated
from .types import DroneState

log = logging.getLogger(__name__)

MAX_SPEED_M_S = 30.0
"""Faster than any multirotor this service flies (PX4's MPC_XY_VEL_MAX is 12 m/s): a
position further from the last good one than this speed allows (plus
:data:`JUMP_SLACK_M`) is refused."""
JUMP_SLACK_M = 3.0
TRUST_AFTER_S = 3.0
"""Positions refused this long in a row are taken as the vehicle's (its estimator was
reset); until then the last good one stands."""
LINK_LOSS_ACTIONS = {"hold": 1, "return": 2, "land": 3}
"""PX4's NAV_DLL_ACT values."""


class PlausibleTrack:
    """Whether each new position is one the vehicle can have reached from the last good one:
    ``accept(moved_m, now)`` with the metres from the last accepted position."""

    def __init__(self) -> None:
        self.last_time: float | None = None
        self.refusing_since: float | None = None
        self.refused = 0

    def accept(self, moved_m: float, now: float) -> bool:
        if self.last_time is not None:
            reach = JUMP_SLACK_M + MAX_SPEED_M_S * max(0.0, now - self.last_time)
            if not moved_m <= reach:  # NaN too
                if self.refusing_since is None:
                    self.refusing_since = now
                if not math.isfinite(moved_m) or now - self.refusing_since < TRUST_AFTER_S:
                    self.refused += 1
                    return False
                log.warning("drone: position jumped %.0f m and stayed: taken as the vehicle's",
                            moved_m)  # fmt: skip
        self.last_time, self.refusing_since = now, None
        return True


PARAMETERS = ("MPC_ACC_HOR", "MPC_JERK_AUTO")
"""The autopilot's parameters read at connect (the brake's limits, :mod:`service.braking`)."""
ACCELERATION_WINDOW_S = 0.3  # the acceleration is the velocity's slope over this long
OFFBOARD_RESENDS = 3  # hold_afresh's setpoint, again, over its instant of Offboard


class LinkError(Exception):
    """A call or wait that could not complete; the message says why."""


def load_mavsdk() -> SimpleNamespace:
    # mavsdk loads a native library. Importing it when a link starts keeps the domain types
    # importable by the pure safety gate (service.safety) without it.
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk, MavsdkError
    from mavsdk.asyncio.plugins.action import ActionAsync, OrbitYawBehavior
    from mavsdk.asyncio.plugins.mavlink_direct import MavlinkDirectAsync
    from mavsdk.asyncio.plugins.param import ParamAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
    from mavsdk.plugins.mavlink_direct import MavlinkMessage

    return SimpleNamespace(
        ComponentType=ComponentType,
        Configuration=Configuration,
        Mavsdk=Mavsdk,
        MavsdkError=MavsdkError,
        ActionAsync=ActionAsync,
        OrbitYawBehavior=OrbitYawBehavior,
        MavlinkDirectAsync=MavlinkDirectAsync,
        MavlinkMessage=MavlinkMessage,
        ParamAsync=ParamAsync,
        TelemetryAsync=TelemetryAsync,
    )


@dataclass(frozen=True)
class VehicleIdentity:
    """Which vehicle the link locks on to, and how it proves it (``service.mavlink_gate``)."""

    system_id: int | None = None
    component_id: int | None = None
    signing_key: bytes | None = field(default=None, repr=False)
    accept_unsigned: bool = False


class VehicleLink:
    """One MAVSDK connection to one autopilot.

    Parameters
    ----------
    url : str
        MAVSDK connection URL, e.g. ``"udpin://127.0.0.1:14540"``.
    command_timeout_s : float
        Longest wait for one call (MAVSDK itself gives up after ~2 s without an ACK).
    field_origin : tuple of float, optional
        The field frame's origin (:mod:`service.frames`); default: the first home reported.
    identity : VehicleIdentity, optional
        Which vehicle to lock on to and the signing key (:mod:`service.mavlink_gate`).
    link_loss : tuple of (str, int, float), optional
        The autopilot's failsafe for losing the service, set at connect: the action
        (``"land"``, ``"hold"``, ``"return"``), the seconds without the service before it
        (``COM_DL_LOSS_T``) and the seconds of Hold before the action (``COM_FAIL_ACT_T``);
        None leaves the autopilot's own.
    """

    def __init__(
        self,
        url: str,
        command_timeout_s: float,
        field_origin: Geo | None = None,
        identity: VehicleIdentity | None = None,
        link_loss: tuple[str, int, float] | None = ("land", 5, 0.0),
    ):
        self.url = url
        self.identity = identity or VehicleIdentity()
        self.link_loss = link_loss
        if link_loss is not None and link_loss[0] not in LINK_LOSS_ACTIONS:
            raise ValueError(f"link-loss action must be one of {sorted(LINK_LOSS_ACTIONS)}")
        self.gate: VehicleGate | None = None
        self._tracks = (PlausibleTrack(), PlausibleTrack())  # global, local positions
        self.command_timeout_s = command_timeout_s
        self.state = DroneState()
        self.field: FieldFrame | None = None
        if field_origin is not None:
            self._set_field(tuple(field_origin))  # type: ignore[arg-type]
        self.global_position: tuple[float, float, float] | None = None  # lat, lon, alt AMSL
        self.velocity_ned: tuple[float, float, float] | None = None
        self.parameters: dict[str, float] = {}  # those of PARAMETERS the vehicle answered
        self._velocities: deque[tuple[float, float, float]] = deque(maxlen=64)  # t, vn, ve
        self.mavsdk_types: SimpleNamespace | None = None
        self._mavsdk: Any = None
        self._action: Any = None
        self._direct: Any = None  # raw MAVLink: the brake's offboard instant (hold_afresh)
        self._system_id = 1
        self._tasks: list[asyncio.Task] = []
        self._calls: set[asyncio.Task] = set()  # MAVSDK calls in flight (in executor threads)
        self._call_lock: asyncio.Lock | None = None
        self._status_since = 0.0  # monotonic time of the last STATUSTEXT

    def _set_field(self, origin: Geo) -> None:
        self.field = FieldFrame(origin)
        self.state.field_origin = origin
        log.info("drone: field origin %.7f, %.7f, %.1f m AMSL", *origin)

    @property
    def ready(self) -> bool:
        """Discovered and connected: calls can be made."""
        return self._action is not None and self.state.connected

    async def start(self) -> None:
        """Open the connection; discovery and telemetry run in the background.

        Raises
        ------
        ConnectionError
            If MAVSDK cannot open ``url`` (bad URL, port in use).
        """
        m = self.mavsdk_types = load_mavsdk()
        self._call_lock = asyncio.Lock()
        config = m.Configuration.create_with_component_type(m.ComponentType.GROUND_STATION)
        self._mavsdk = m.Mavsdk(config)
        ident = self.identity
        try:
            if gated(self.url):
                self.gate = VehicleGate(
                    self.url, ident.system_id, ident.component_id, ident.signing_key,
                    ident.accept_unsigned,
                )  # fmt: skip
                await self._mavsdk.add_any_connection("raw://")
                # The asyncio wrapper does not offer the raw-bytes calls; the Mavsdk it wraps does
                raw = self._mavsdk._mavsdk
                self.gate.start(raw.pass_received_raw_bytes)
                raw.subscribe_raw_bytes_to_be_sent(self.gate.send)
            elif ident.signing_key is not None:
                raise ConnectionError(f"MAVLink signing needs a UDP link, not {self.url!r}")
            else:
                log.warning("drone: %s is not UDP: no vehicle lock, no signing", self.url)
                await self._mavsdk.add_any_connection(self.url)
        except (m.MavsdkError, ConnectionError, ValueError) as error:
            if self.gate is not None:
                self.gate.close()
            self._mavsdk.destroy()
            self._mavsdk = None
            raise ConnectionError(f"MAVSDK cannot open {self.url!r}: {error}") from error
        self._tasks.append(asyncio.create_task(self._discover(), name="vehicle-discover"))

    async def close(self) -> None:
        """Stop telemetry, wait for calls in flight, release MAVSDK."""
        for task in self._tasks:
            task.cancel()
        await asyncio.gather(*self._tasks, return_exceptions=True)
        if self._calls:  # a blocked MAVSDK call must return before MAVSDK is destroyed
            await asyncio.wait(self._calls, timeout=self.command_timeout_s)
        if self.gate is not None:
            self.gate.close()
        if self._mavsdk is not None:
            self._mavsdk.destroy()
            self._mavsdk = None
        self.state.connected = False

    def near_last_good(self, point: Geo, within_m: float) -> Geo:
        """``point`` pulled to within ``within_m`` (horizontally) of the last good position:
        where a brake's reposition aims is never far from where the vehicle is known to be."""
        here = self.global_position
        if here is None:
            raise LinkError("the vehicle has not reported its position yet")
        north, east, _ = FieldFrame(here).to_ned(point)
        distance = math.hypot(north, east)
        if not math.isfinite(distance):
            return here
        if distance <= within_m:
            return point
        log.warning("drone: stop aim %.0f m away pulled to %.0f m", distance, within_m)
        scale = within_m / distance
        return FieldFrame(here).to_global((north * scale, east * scale, 0.0))

    async def call(self, name: str, fn: Callable[[Any], Awaitable[Any]], plugin: Any = None) -> Any:
        """Run ``fn(action_plugin)`` (or ``fn(plugin)``), serialised with other calls and
        shielded from cancel.

        Raises
        ------
        LinkError
            On a timeout or a MAVSDK error (with the autopilot's STATUSTEXT, if it said why).
        """
        assert self._call_lock is not None and self.mavsdk_types is not None
        lock, m = self._call_lock, self.mavsdk_types
        action = self._action if plugin is None else plugin
        since = time.monotonic()

        async def locked() -> Any:
            async with lock:
                return await fn(action)

        task = asyncio.create_task(locked(), name=f"mavsdk-{name}")
        self._calls.add(task)
        task.add_done_callback(self._calls.discard)
        try:
            return await asyncio.wait_for(asyncio.shield(task), timeout=self.command_timeout_s)
        except TimeoutError:
            raise LinkError(f"{name}: no answer within {self.command_timeout_s:g} s") from None
        except m.MavsdkError as error:
            result = getattr(error, "result", None)
            why = result.name if result is not None else str(error)
            text = self.state.status_text
            if text and self._status_since >= since:
                why = f"{why} ({text})"
            raise LinkError(f"{name}: {why}") from None

    async def hold_afresh(self, dwell_s: float) -> None:
        """Enter Hold from another mode, so that the autopilot brakes on its own terms.

        PX4 (and the simulator) ignore a switch to Hold while in Hold, where a goto runs;
        entered from another mode, Hold brakes to the point its trajectory can stop at,
        starting from the vehicle's own state. The other mode is Offboard, for ``dwell_s``:
        a setpoint asking for no acceleration at all (no position, no velocity), Offboard,
        the setpoint again :data:`OFFBOARD_RESENDS` times over ``dwell_s``, then Hold. An
        acceleration setpoint also clears the velocity loop's integral, which otherwise
        carries a braking vehicle on past its stop and back (sent only before the switch,
        it is overwritten by Hold's flight task and nothing is cleared: measured, 1 m back
        from 3.8 m/s). A few setpoints, not a stream: if nothing follows them (this process
        hangs), the autopilot's offboard-loss failsafe ends Offboard within COM_OF_LOSS_T.

        Raises
        ------
        LinkError
            If the autopilot refuses Offboard (it is then still in its old mode) or a call
            fails; the caller brakes another way.
        """
        m = self.mavsdk_types
        assert m is not None and self._direct is not None
        target = {"target_system": self._system_id, "target_component": 1}
        setpoint = {
            **target,
            "time_boot_ms": 0,
            "coordinate_frame": 1,  # MAV_FRAME_LOCAL_NED
            "type_mask": 0b110000111111,  # position, velocity, yaw, yaw rate ignored
            **{f: 0.0 for f in ("x", "y", "z", "vx", "vy", "vz", "afx", "afy", "afz")},
            "yaw": 0.0,
            "yaw_rate": 0.0,
        }
        offboard = {**target, "command": 176, "confirmation": 0, "param1": 1.0, "param2": 6.0}
        offboard.update({f"param{i}": 0.0 for i in range(3, 8)})

        def message(name: str, fields: dict) -> Any:
            return m.MavlinkMessage(name, 0, 0, self._system_id, 1, json.dumps(fields))

        async def offboard_instant(direct: Any) -> None:
            target = message("SET_POSITION_TARGET_LOCAL_NED", setpoint)
            await direct.send_message(target)  # Offboard is entered only with a setpoint
            ack = await direct.send_command(message("COMMAND_LONG", offboard))
            result = json.loads(ack.fields_json).get("result") if ack.fields_json else None
            if result != 0:
                raise m.MavsdkError(f"Offboard refused (MAV_RESULT {result})")
            # Again once in Offboard: until Hold's flight task stops, it overwrote the first
            # one, and the old goto trajectory would be flown on with its integral kept.
            for _ in range(OFFBOARD_RESENDS):
                await direct.send_message(target)
                await asyncio.sleep(dwell_s / OFFBOARD_RESENDS)

        await self.call("offboard", offboard_instant, plugin=self._direct)
        await self.call("hold", lambda action: action.hold())

    async def wait_until(
        self, done: Callable[[DroneState], bool], what: str, timeout: float
    ) -> None:
        """Return once ``done(state)``; LinkError if the link drops or ``timeout`` passes."""
        deadline = time.monotonic() + timeout
        while not done(self.state):
            if not self.state.connected:
                raise LinkError(f"link lost while waiting for {what}")
            if time.monotonic() >= deadline:
                raise LinkError(f"timed out after {timeout:g} s waiting for {what}")
            await asyncio.sleep(0.05)

    async def _discover(self) -> None:
        m = self.mavsdk_types
        assert m is not None
        system = None
        while system is None:  # negative timeout: wait until an autopilot is heard
            system = await self._mavsdk.first_autopilot(-1.0)
            if system is None:
                await asyncio.sleep(0.5)  # destroy() ends the wait with None
        self._action = m.ActionAsync(system)
        self._direct = m.MavlinkDirectAsync(system)
        self._system_id = await system.get_system_id()
        telemetry = m.TelemetryAsync(system)
        self.state.connected = await system.is_connected()
        log.info("drone: autopilot discovered on %s", self.url)
        s = self.state
        if self.gate is not None and self.gate.vehicle is not None:
            signed = " (signed)" if self.identity.signing_key is not None else ""
            s.vehicle = "system {} component {} at {}:{}{}".format(
                *self.gate.vehicle, *(self.gate.address or ("?", 0)), signed
            )
        param = m.ParamAsync(system)  # one plugin: the failsafe set, the brake's limits read
        self._tasks.append(asyncio.create_task(self._set_link_loss(param)))

        def connected(value: bool) -> None:
            if s.connected != value:
                log.warning("drone: link %s (%s)", "regained" if value else "lost", self.url)
            s.connected = value

        def position(p: Any) -> None:
            fix = (p.latitude_deg, p.longitude_deg, p.absolute_altitude_m)
            if not all(math.isfinite(c) for c in fix):
                return
            last = self.global_position
            moved = math.hypot(*FieldFrame(last).to_ned(fix)[:2]) if last is not None else 0.0
            if not self._plausible(0, moved):
                return
            s.latitude_deg, s.longitude_deg = p.latitude_deg, p.longitude_deg
            s.relative_altitude_m = p.relative_altitude_m
            self.global_position = fix
            if self.field is not None:
                s.field_ned = self.field.to_ned(self.global_position)

        def position_velocity(pv: Any) -> None:
            p, v = pv.position, pv.velocity
            last = s.position_ned
            moved = math.dist((p.north_m, p.east_m), last[:2]) if last is not None else 0.0
            if not self._plausible(1, moved):
                return
            s.position_ned = (p.north_m, p.east_m, p.down_m)
            s.velocity_ned = self.velocity_ned = (v.north_m_s, v.east_m_s, v.down_m_s)
            self._velocities.append((time.monotonic(), v.north_m_s, v.east_m_s))

        def armed(value: bool) -> None:
            s.armed = value

        def in_air(value: bool) -> None:
            s.in_air = value

        def flight_mode(mode: Any) -> None:
            s.flight_mode = mode.name

        def battery(b: Any) -> None:
            s.battery_percent = b.remaining_percent if math.isfinite(b.remaining_percent) else None

        def home(h: Any) -> None:
            if math.isfinite(h.latitude_deg) and math.isfinite(h.longitude_deg):
                s.home = (h.latitude_deg, h.longitude_deg, h.absolute_altitude_m)
                if self.field is None:  # the field origin: the first home this service sees
                    self._set_field(s.home)

        def health(value: bool) -> None:
            s.health_ok = value

        def status_text(t: Any) -> None:
            s.status_text, s.status_text_time = t.text, time.time()
            self._status_since = time.monotonic()

        streams: list[tuple[AsyncIterator[Any], Callable[[Any], None]]] = [
            (system.is_connected_state(), connected),
            (telemetry.subscribe_position(), position),
            (telemetry.subscribe_position_velocity_ned(), position_velocity),
            (telemetry.subscribe_armed(), armed),
            (telemetry.subscribe_in_air(), in_air),
            (telemetry.subscribe_flight_mode(), flight_mode),
            (telemetry.subscribe_battery(), battery),
            (telemetry.subscribe_home(), home),
            (telemetry.subscribe_health_all_ok(), health),
            (telemetry.subscribe_status_text(), status_text),
        ]
        for stream, apply in streams:
            self._tasks.append(asyncio.create_task(self._follow(stream, apply)))
        self._tasks.append(asyncio.create_task(self._read_parameters(param)))

    async def _read_parameters(self, param: Any) -> None:
        """Read :data:`PARAMETERS` once; one the vehicle does not answer is left out (the
        caller keeps its default)."""
        for name in PARAMETERS:
            try:
                value = await asyncio.wait_for(param.get_param_float(name), self.command_timeout_s)
            except Exception as error:  # MavsdkError, a timeout: the default stays
                log.warning("drone: parameter %s not read (%s)", name, error)
                continue
            if isinstance(value, float) and math.isfinite(value):
                self.parameters[name] = value
                log.info("drone: %s = %g", name, value)

    def acceleration_ned(self) -> tuple[float, float] | None:
        """Horizontal acceleration (north, east, m/s^2): the least-squares slope of the
        velocity over the last :data:`ACCELERATION_WINDOW_S`; None with fewer than 3 samples."""
        if not self._velocities:
            return None
        newest = self._velocities[-1][0]
        window = [v for v in self._velocities if newest - v[0] <= ACCELERATION_WINDOW_S]
        if len(window) < 3:
            return None
        times = [t for t, _, _ in window]
        mean_t = sum(times) / len(times)
        spread = sum((t - mean_t) ** 2 for t in times)
        if spread <= 0:
            return None
        slopes = []
        for axis in (1, 2):
            values = [v[axis] for v in window]
            mean_v = sum(values) / len(values)
            slopes.append(
                sum((t - mean_t) * (x - mean_v) for t, x in zip(times, values, strict=True))
                / spread
            )
        return slopes[0], slopes[1]

    def _plausible(self, which: int, moved_m: float) -> bool:
        """Whether a position ``moved_m`` from the last good one (0: global, 1: local) is
        one the vehicle can have reached; counted if not."""
        if self._tracks[which].accept(moved_m, time.monotonic()):
            return True
        self.state.refused_messages = self._refused()
        return False

    def _refused(self) -> int:
        gate = sum(self.gate.refused.values()) if self.gate is not None else 0
        return gate + sum(track.refused for track in self._tracks)

    async def _set_link_loss(self, param: Any) -> None:
        """Set the autopilot's failsafe for losing the service (PX4 NAV_DLL_ACT,
        COM_DL_LOSS_T) and read it back; the outcome goes in ``state.link_loss_failsafe``."""
        if self.link_loss is None:
            self.state.link_loss_failsafe = "left as the autopilot has it"
            return
        action, seconds, hold = self.link_loss
        m = self.mavsdk_types
        assert m is not None
        for attempt in range(5):
            try:
                await param.set_param_int("COM_DL_LOSS_T", int(seconds))
                await param.set_param_float("COM_FAIL_ACT_T", float(hold))
                await param.set_param_int("NAV_DLL_ACT", LINK_LOSS_ACTIONS[action])
                act = await param.get_param_int("NAV_DLL_ACT")
                after = await param.get_param_int("COM_DL_LOSS_T")
                held = await param.get_param_float("COM_FAIL_ACT_T")
            except m.MavsdkError as error:
                why = getattr(getattr(error, "result", None), "name", str(error))
                self.state.link_loss_failsafe = f"not set: {why}"
                await asyncio.sleep(1.0 + attempt)
                continue
            names = {v: k for k, v in LINK_LOSS_ACTIONS.items()}
            first = f"hold {held:g} s, then " if held > 0 else ""
            self.state.link_loss_failsafe = (
                f"{first}{names.get(act, act)} after {after} s without us"
            )
            log.info("drone: if the vehicle loses the service: %s", self.state.link_loss_failsafe)
            return
        log.warning("drone: link-loss failsafe %s", self.state.link_loss_failsafe)

    async def _follow(self, stream: AsyncIterator[Any], apply: Callable[[Any], None]) -> None:
        """Apply each item of a telemetry stream to the state until cancelled."""
        async for item in stream:
            try:
                apply(item)
            except (AttributeError, TypeError, ValueError):  # one odd message, not the stream
                log.exception("drone: bad telemetry item %r", item)
            self.state.updated_monotonic = time.monotonic()
            if self.gate is not None:
                self.state.refused_messages = self._refused()
