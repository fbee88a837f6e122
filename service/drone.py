"""The drone adapter: intents in, the vehicle flown through MAVSDK (style rule 4).

The rest of the service speaks in :class:`~service.types.Intent` s (take off, land, hover,
summon, circle, stop) and reads a :class:`~service.types.DroneState`; this module carries
intents out. The MAVSDK plumbing (connection, telemetry, one call at a time) is
:class:`service.vehicle_link.VehicleLink`. The model:

* **One worker, an order by safety.** :meth:`Drone.request` never blocks. One intent runs at
  a time and at most one waits; :mod:`service.intent_order` decides where a new one goes
  (a land is never cancelled by a hover or a stop; a stop or a hover halts a summon at
  once). A displaced or dropped intent is recorded ``"superseded..."``.
* **Stopping works on PX4.** A hover or a stop brakes with a reposition to where the vehicle
  will come to rest (PX4 ignores Hold while it already is in Hold, and a goto runs inside
  Hold), confirmed in telemetry: done when the speed is under ``settled_speed_m_s``,
  re-sent from the new position every ``stop_confirm_s`` until it is.
* **Targets in the field frame.** A summon's target and the user's position are metres from
  the field origin (:mod:`service.frames`), converted to WGS84 with it; the summon is
  refused if its straight path would pass nearer the user than ``user_clearance_m``.
* **Actions finish in telemetry, not at the acknowledgement.** ``take_off`` at the height,
  ``summon`` stopped near the target, ``land`` on the ground and disarmed, ``circle`` once
  the orbit shows, ``hover`` / ``stop`` at standstill.
* **Nothing escapes the worker.** MAVSDK errors, timeouts and a dropped link become a
  ``"failed: <why>"`` record; refusals the adapter can tell in advance are
  ``"refused: <why>"``.
* **A lost link.** Intents that move the vehicle fail at once (no stale command flies when
  the link returns). Land, stop and hover wait for the link and go out when it is back; one
  that was running when the link dropped waits and is sent again, until it is done or
  superseded.

>>> drone = Drone("udpin://127.0.0.1:14540")  # doctest: +SKIP
>>> await drone.start(); await drone.wait_connected(10)  # doctest: +SKIP
>>> drone.request(Intent("take_off", source="alice", height_m=3.0))  # doctest: +SKIP
"""

from __future__ import annotations

import asyncio
import logging
import math
import threading
import time
from collections import deque
from collections.abc import Awaitable, Callable
from dataclasses import dataclass, replace
from typing import Any

from .frames import FieldFrame, Geo, Ned
from .intent_order import admit
from .types import Action, CommandRecord, DroneState, Intent
from .vehicle_link import LinkError, VehicleIdentity, VehicleLink

log = logging.getLogger(__name__)

# Where a braking vehicle comes to rest: it flies on for the command's latency, then slows at
# a steady rate. PX4 SITL, stopped from 3.7 m/s, came to rest 4.5 m on (docs/sim.md).
BRAKE_LATENCY_S = 0.5
BRAKE_DECELERATION = 2.5  # m/s^2
STOP_NEAR_M = 2.0  # a stop is done when slow and this near where it was aimed
STOP_AIM_MAX_M = 10.0
"""The farthest a stop aims from the last good position (issue 19: a spoofed position 1 km
away made the stop a reposition there); 4.5 m/s, pantomime's fastest, brakes in ~6 m."""
_WAIT_FOR_LINK = (Action.LAND, Action.STOP, Action.HOVER)  # they wait for a lost link
RETRY_S = 1.0  # a land, stop or hover that failed goes again after this
LIVE_RETRIES = 5  # ... at most this many times while the link is up (unbounded while down)


@dataclass(frozen=True)
class DroneSettings:
    """How the adapter flies.

    Parameters
    ----------
    takeoff_height_m, orbit_radius_m, orbit_speed_m_s : float
        Defaults for intents that do not say.
    command_timeout_s : float
        Longest wait for one MAVSDK call (MAVSDK itself gives up after ~2 s without an ACK).
    action_timeout_s : float
        Longest wait for an action to complete in telemetry (climb, flight, landing).
    arrive_tolerance_m : float
        Summon is done within this distance of the target...
    settled_speed_m_s : float
        ...moving slower than this; a stop or hover is done below this speed.
    stop_confirm_s : float
        How long a stop's reposition may take to bring the vehicle to rest before it is sent
        again from where the vehicle is then (measured: ``docs/sim.md``).
    user_clearance_m : float
        The closest a summon's straight path may pass the user.
    height_tolerance_m : float
        Take-off is done within this of the height.
    field_origin : tuple of float, optional
        Latitude, longitude, altitude AMSL of the field frame's origin; default: the first
        home position the vehicle reports.
    history : int
        Command records kept.
    """

    takeoff_height_m: float = 3.0
    orbit_radius_m: float = 2.0
    orbit_speed_m_s: float = 1.0
    command_timeout_s: float = 10.0
    action_timeout_s: float = 60.0
    arrive_tolerance_m: float = 0.5
    settled_speed_m_s: float = 0.3
    stop_confirm_s: float = 6.0
    user_clearance_m: float = 1.5
    height_tolerance_m: float = 0.3
    field_origin: Geo | None = None
    history: int = 200
    identity: VehicleIdentity | None = None  # which vehicle, signing (service.mavlink_gate)
    link_loss: tuple[str, int, float] | None = ("land", 5, 0.0)  # autopilot failsafe, at connect

    def __post_init__(self) -> None:
        for name in (
            "takeoff_height_m",
            "orbit_radius_m",
            "orbit_speed_m_s",
            "command_timeout_s",
            "action_timeout_s",
            "arrive_tolerance_m",
            "settled_speed_m_s",
            "stop_confirm_s",
            "user_clearance_m",
            "height_tolerance_m",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"DroneSettings.{name} must be a positive number, got {value}")
        if self.field_origin is not None:
            FieldFrame(tuple(self.field_origin))  # type: ignore[arg-type]  # raises if bad
        if self.history < 1:
            raise ValueError(f"DroneSettings.history must be >= 1, got {self.history}")


class _Failed(Exception):
    """An action that cannot complete; its message becomes ``"failed: <message>"``."""


class _Refused(Exception):
    """An action that makes no sense in the vehicle's state: ``"refused: <message>"``."""


@dataclass
class _Request:
    intent: Intent
    requested: float  # wall time (time.time)


def path_clearance(start: Ned, end: Ned, point: Ned) -> float:
    """Horizontal distance from ``point`` to the segment ``start`` -> ``end`` (metres).

    >>> path_clearance((10.0, 0.0, -3.0), (-10.0, 0.0, -3.0), (0.0, 1.0, 0.0))
    1.0
    """
    sn, se = start[0], start[1]
    dn, de = end[0] - sn, end[1] - se
    length2 = dn * dn + de * de
    along = (point[0] - sn) * dn + (point[1] - se) * de
    s = 0.0 if length2 == 0 else max(0.0, min(1.0, along / length2))
    return math.hypot(point[0] - (sn + s * dn), point[1] - (se + s * de))


class Drone:
    """One vehicle over MAVSDK, driven by :class:`~service.types.Intent` s.

    Parameters
    ----------
    url : str
        MAVSDK connection URL, e.g. ``"udpin://127.0.0.1:14540"``.
    settings : DroneSettings, optional
    on_command : callable, optional
        Called on the event loop with each :class:`~service.types.CommandRecord` as it is
        made (the console's command log); it must return at once.
    """

    def __init__(
        self,
        url: str,
        settings: DroneSettings | None = None,
        on_command: Callable[[CommandRecord], None] | None = None,
    ):
        self.url = url
        self.settings = settings if settings is not None else DroneSettings()
        self.on_command = on_command
        self._link = VehicleLink(
            url,
            self.settings.command_timeout_s,
            self.settings.field_origin,
            self.settings.identity,
            self.settings.link_loss,
        )
        self._state = self._link.state
        self._records: deque[CommandRecord] = deque(maxlen=self.settings.history)
        self._started = False
        self._loop: asyncio.AbstractEventLoop | None = None
        self._loop_thread: int | None = None
        self._tasks: list[asyncio.Task] = []
        self._wake: asyncio.Event | None = None
        self._waiting: _Request | None = None
        self._running: _Request | None = None
        self._current: asyncio.Task | None = None
        self._closed = False

    # -- public API --------------------------------------------------------------------------

    @property
    def state(self) -> DroneState:
        """A snapshot of the vehicle's state (a copy: it does not change under you)."""
        return replace(self._state)

    @property
    def field(self) -> FieldFrame | None:
        """The field frame, once its origin is known."""
        return self._link.field

    @property
    def running(self) -> Intent | None:
        """The intent being carried out, if any."""
        return self._running.intent if self._running is not None else None

    @property
    def waiting(self) -> Intent | None:
        """The intent that runs next, if any (at most one waits)."""
        return self._waiting.intent if self._waiting is not None else None

    @property
    def commands(self) -> list[CommandRecord]:
        """What became of the latest intents, oldest first (at most ``settings.history``)."""
        return list(self._records)

    async def start(self) -> None:
        """Open the link and return; discovery, telemetry and the worker run in the background.

        Raises
        ------
        ConnectionError
            If MAVSDK cannot open ``url`` (bad URL, port in use).
        RuntimeError
            If called twice.
        """
        if self._started or self._closed:
            raise RuntimeError("Drone.start() may be called once (make a new Drone instead)")
        self._started = True
        self._loop = asyncio.get_running_loop()
        self._loop_thread = threading.get_ident()
        self._wake = asyncio.Event()
        await self._link.start()
        self._tasks.append(asyncio.create_task(self._worker(), name="drone-worker"))
        if self._waiting is not None:
            self._wake.set()

    async def close(self) -> None:
        """Stop the worker and telemetry, wait for MAVSDK calls in flight, release MAVSDK."""
        if self._closed:
            return
        self._closed = True
        if self._waiting is not None:
            self._record(self._waiting, "failed: the drone adapter closed", 0.0)
            self._waiting = None
        if self._current is not None:
            self._current.cancel()
        for task in self._tasks:
            task.cancel()
        await asyncio.gather(*self._tasks, return_exceptions=True)
        await self._link.close()

    async def __aenter__(self) -> Drone:
        await self.start()
        return self

    async def __aexit__(self, *exc: object) -> None:
        await self.close()

    async def wait_connected(self, timeout: float) -> bool:
        """True once the vehicle is connected, False if ``timeout`` seconds pass first."""
        deadline = time.monotonic() + timeout
        while not self._state.connected:
            if time.monotonic() >= deadline:
                return False
            await asyncio.sleep(0.05)
        return True

    def request(self, intent: Intent) -> None:
        """Ask for ``intent``; never blocks, never raises for the vehicle's sake.

        Where it goes is :func:`service.intent_order.admit`'s decision. Safe to call from
        another thread (it hops onto the event loop).
        """
        if not isinstance(intent, Intent):
            raise TypeError(f"request() takes an Intent, got {type(intent).__name__}")
        loop = self._loop
        if loop is not None and threading.get_ident() != self._loop_thread:
            loop.call_soon_threadsafe(self.request, intent)
            return
        new = _Request(intent, time.time())
        if self._closed:
            self._record(new, "failed: the drone adapter is closed", 0.0)
            return
        running = self._running.intent if self._running is not None else None
        waiting = self._waiting.intent if self._waiting is not None else None
        admission = admit(intent, running, waiting)
        if admission.dropped:
            self._record(new, admission.dropped, 0.0)
            return
        if self._waiting is not None:
            self._supersede(self._waiting, f"superseded by {intent.action.value}")
        self._waiting = new
        if admission.preempt and self._current is not None and not self._current.done():
            self._current.cancel()
        if self._wake is not None:
            self._wake.set()

    # -- the worker --------------------------------------------------------------------------

    async def _worker(self) -> None:
        assert self._wake is not None
        while True:
            await self._wake.wait()
            self._wake.clear()
            while self._waiting is not None:
                request, self._waiting = self._waiting, None
                await self._run(request)

    async def _run(self, request: _Request) -> None:
        intent = request.intent
        t0 = time.monotonic()
        request.requested = time.time()
        task = asyncio.create_task(self._execute(intent), name=f"drone-{intent.action}")
        self._current, self._running = task, request
        try:
            await asyncio.wait({task})
        except asyncio.CancelledError:  # the adapter is closing
            task.cancel()
            await asyncio.gather(task, return_exceptions=True)
            self._record(request, "failed: the drone adapter closed", 0.0)
            raise
        finally:
            self._current = self._running = None
        if task.cancelled():
            waiting = self._waiting.intent.action.value if self._waiting is not None else "?"
            result = f"superseded by {waiting}"
        else:
            error = task.exception()
            if error is None:
                result = "ok"
            elif isinstance(error, _Refused):
                result = f"refused: {error}"
            elif isinstance(error, _Failed):
                result = f"failed: {error}"
            else:  # a bug or an unexpected MAVSDK error: log it, never let it kill the worker
                log.error("drone: %s raised", intent.action, exc_info=error)
                result = f"failed: {type(error).__name__}: {error}"
        duration = time.monotonic() - t0
        self._record(request, result, duration)
        log.info("drone: %s from %s -> %s (%.2f s)", intent.action, intent.source, result, duration)

    def _supersede(self, request: _Request, why: str) -> None:
        self._record(request, why, time.time() - request.requested)

    def _record(self, request: _Request, result: str, duration: float) -> None:
        record = CommandRecord(request.requested, request.intent, result, duration)
        self._records.append(record)
        if self.on_command is not None:
            try:
                self.on_command(record)
            except Exception:  # a listener's bug must never stop the worker
                log.exception("drone: on_command raised for %s", record)

    async def _execute(self, intent: Intent) -> None:
        if intent.action not in _WAIT_FOR_LINK:
            if not self._link.ready:
                raise _Failed("not connected to the vehicle")
            await self._action(intent)
            return
        # A land, stop or hover is never lost to a dropped link: it waits for the link, and
        # if the link drops while it runs, it waits again and is sent again, until it is
        # done or superseded (the worker cancels it).
        failures_on_a_live_link = 0
        attempt = 0
        while True:
            if not self._link.ready:
                log.warning("drone: %s waits for the vehicle link", intent.action)
                while not self._link.ready:
                    await asyncio.sleep(0.1)
                if attempt and intent.action == Action.LAND and not self._state.in_air:
                    if not self._state.armed:
                        return  # it landed (and disarmed) while we could not hear it
            attempt += 1
            try:
                await self._action(intent)
                return
            except _Failed as error:
                # MAVSDK gives up on a command after 2 s and sees a lost link only after 3 s:
                # a timeout is often the link going. Either way the command goes again.
                await asyncio.sleep(RETRY_S)
                if self._link.ready:
                    failures_on_a_live_link += 1
                    if failures_on_a_live_link >= LIVE_RETRIES:
                        raise
                log.warning("drone: %s failed (%s); sending it again", intent.action, error)

    async def _action(self, intent: Intent) -> None:
        action = {
            Action.TAKE_OFF: self._take_off,
            Action.LAND: self._land,
            Action.HOVER: self._brake,
            Action.STOP: self._brake,
            Action.SUMMON: self._summon,
            Action.CIRCLE: self._circle,
        }[intent.action]
        await action(intent)

    # -- the actions ---------------------------------------------------------------------------

    async def _take_off(self, intent: Intent) -> None:
        height = intent.height_m if intent.height_m is not None else self.settings.takeoff_height_m
        if not (math.isfinite(height) and height > 0):
            raise _Refused(f"take-off height {height} m is not a positive number")
        if self._state.in_air:
            raise _Refused("already in the air")
        await self._call("set_takeoff_altitude", lambda a: a.set_takeoff_altitude(height))
        if not self._state.armed:
            await self._call("arm", lambda a: a.arm())
        await self._call("takeoff", lambda a: a.takeoff())
        tolerance, settled = self.settings.height_tolerance_m, self.settings.settled_speed_m_s

        def reached(s: DroneState) -> bool:  # at the height and no longer climbing
            velocity = self._link.velocity_ned
            return (
                s.relative_altitude_m is not None
                and abs(s.relative_altitude_m - height) < tolerance
                and velocity is not None
                and abs(velocity[2]) < settled
            )

        await self._wait_until(reached, f"the take-off height {height:.1f} m")

    async def _land(self, intent: Intent) -> None:
        if not self._state.armed and not self._state.in_air:
            raise _Refused("on the ground already")
        await self._call("land", lambda a: a.land())
        await self._wait_until(
            lambda s: not s.in_air and not s.armed, "touchdown and disarm after landing"
        )

    async def _brake(self, intent: Intent) -> None:
        """Stop and hold: a reposition to where the vehicle comes to rest, until it has.

        PX4 ignores a switch to Hold while in Hold, and a goto runs inside Hold, so Hold
        alone does not stop a summon; a reposition does, on PX4 and on the simulator. Done
        when the vehicle is under ``settled_speed_m_s`` near where it was aimed; sent again
        from where the vehicle is if that has not happened within ``stop_confirm_s``.
        """
        if not self._state.in_air:
            return  # on the ground nothing moves
        if self._state.flight_mode == "LAND":
            return  # landing is already the safest way to stop
        bound = self.settings.stop_confirm_s
        attempt = 0
        while True:
            attempt += 1
            try:
                rest = self._rest_point()
                await self._reposition(rest)
                await self._link.wait_until(self._at_rest_near(rest), "standstill", bound)
                return
            except LinkError as error:
                if not self._state.connected:
                    raise _Failed(str(error)) from None
                log.warning("drone: still moving after stop attempt %d; sending it again", attempt)

    async def _summon(self, intent: Intent) -> None:
        target = intent.target_ned
        if target is None:
            raise _Refused("summon needs a target (target_ned)")
        if not all(math.isfinite(c) for c in target):
            raise _Refused(f"summon target {target} is not finite")
        if not self._state.in_air:
            raise _Refused("not in the air")
        field, here = self._link.field, self._state.field_ned
        if field is None or here is None:
            raise _Failed("the vehicle has not reported its position and home yet")
        user = intent.user_ned
        if user is not None:
            clearance = path_clearance(here, target, user)
            if clearance < self.settings.user_clearance_m:
                raise _Refused(
                    f"the path to {tuple(round(c, 1) for c in target)} would pass "
                    f"{clearance:.1f} m from the user (at least {self.settings.user_clearance_m:g})"
                )
        lat, lon, alt = field.to_global(target)
        await self._call("goto_location", lambda a: a.goto_location(lat, lon, alt, math.nan))
        tolerance, settled = self.settings.arrive_tolerance_m, self.settings.settled_speed_m_s

        def arrived(s: DroneState) -> bool:
            return (
                s.field_ned is not None
                and math.dist(s.field_ned, target) < tolerance
                and self._speed() < settled
            )

        await self._wait_until(arrived, f"arrival at {tuple(round(c, 1) for c in target)}")

    async def _circle(self, intent: Intent) -> None:
        radius = intent.radius_m if intent.radius_m is not None else self.settings.orbit_radius_m
        if not (math.isfinite(radius) and radius > 0):
            raise _Refused(f"orbit radius {radius} m is not a positive number")
        if not self._state.in_air or self._link.global_position is None:
            raise _Refused("not in the air")
        lat, lon, alt = self._link.global_position
        speed = self.settings.orbit_speed_m_s
        assert self._link.mavsdk_types is not None
        yaw = self._link.mavsdk_types.OrbitYawBehavior.HOLD_FRONT_TO_CIRCLE_CENTER
        await self._call("do_orbit", lambda a: a.do_orbit(radius, speed, yaw, lat, lon, alt))
        # PX4's Orbit is reported by MAVSDK as POSCTL (it has no orbit flight mode), and only
        # with the next 1 Hz heartbeat.
        await self._wait_until(
            lambda s: s.flight_mode == "POSCTL",
            "the orbit to begin",
            self.settings.command_timeout_s,
        )

    # -- plumbing ------------------------------------------------------------------------------

    def _speed(self) -> float:
        velocity = self._link.velocity_ned
        return math.hypot(*velocity) if velocity is not None else math.inf

    async def _reposition(self, point: Geo) -> None:
        lat, lon, alt = point
        await self._call("goto_location", lambda a: a.goto_location(lat, lon, alt, math.nan))

    def _at_rest_near(self, rest: Geo) -> Callable[[DroneState], bool]:
        """A condition: slower than ``settled_speed_m_s`` and within :data:`STOP_NEAR_M` of
        ``rest`` (a vehicle slowing through zero as it turns back after an overshoot is not
        at rest; PX4 creeps its last metre to a reposition target, which is)."""
        field = FieldFrame(rest)

        def at_rest(_: DroneState) -> bool:
            position = self._link.global_position
            if position is None or self._speed() >= self.settings.settled_speed_m_s:
                return False
            return math.hypot(*field.to_ned(position)[:2]) < STOP_NEAR_M

        return at_rest

    def _rest_point(self) -> Geo:
        """Where the vehicle comes to rest if it brakes now (``v * latency + v^2 / 2a``
        ahead), at its current altitude (WGS84)."""
        position, velocity = self._link.global_position, self._link.velocity_ned
        if position is None:
            raise _Failed("the vehicle has not reported its position yet")
        if velocity is None:
            return position
        vn, ve, _ = velocity
        reach = BRAKE_LATENCY_S + math.hypot(vn, ve) / (2 * BRAKE_DECELERATION)  # seconds of v
        rest = FieldFrame(position).to_global((vn * reach, ve * reach, 0.0))
        # A stop never aims far from the last good position, whatever telemetry says
        return self._link.near_last_good(rest, STOP_AIM_MAX_M)

    async def _call(self, name: str, fn: Callable[[Any], Awaitable[Any]]) -> Any:
        try:
            return await self._link.call(name, fn)
        except LinkError as error:
            raise _Failed(str(error)) from None

    async def _wait_until(
        self, done: Callable[[DroneState], bool], what: str, timeout: float | None = None
    ) -> None:
        timeout = self.settings.action_timeout_s if timeout is None else timeout
        try:
            await self._link.wait_until(done, what, timeout)
        except LinkError as error:
            raise _Failed(str(error)) from None


__all__ = ["Drone", "DroneSettings", "path_clearance"]
