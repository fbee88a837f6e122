"""The drone adapter: intents in, the vehicle flown through MAVSDK (style rule 4).

The rest of the service speaks in :class:`~service.types.Intent` s (take off, land, hover,
summon, circle, stop) and reads a :class:`~service.types.DroneState`; this module carries
intents out. The MAVSDK plumbing (connection, telemetry, one call at a time) is
:class:`service.vehicle_link.VehicleLink`. The model:

* **One worker, an order by safety.** :meth:`Drone.request` never blocks. One intent runs at
  a time and a few wait; :mod:`service.intent_order` decides where a new one goes (a land
  is never cancelled by a hover or a stop; a stop or a hover halts a summon at once; mimes
  made during a long take-off wait in the order mimed). A displaced or dropped intent is
  recorded ``"superseded..."``.
* **The stop** (:meth:`Drone.stop_and_hold`, :meth:`Drone._brake`): Hold entered afresh,
  so that PX4 brakes along its own trajectory from the vehicle's state and the velocity
  integral that held the drag is let go (PX4 ignores Hold while in Hold, where a goto
  runs): no travel back, one action, confirmed at a standstill in telemetry.
* **Targets in the field frame.** A summon's target and the user's position are metres from
  the field origin (:mod:`service.frames`), converted to WGS84 with it; the summon is
  refused if its straight path would pass nearer the user than ``user_clearance_m`` (the
  safety distance), and braked if it would come to rest nearer (:meth:`predicted_rest`).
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

from .braking import BrakingLimits, rest_distance
from .frames import FieldFrame, Geo, Ned
from .intent_order import admit
from .types import Action, CommandRecord, DroneState, Intent
from .vehicle_link import LinkError, VehicleIdentity, VehicleLink

log = logging.getLogger(__name__)

OFFBOARD_INSTANT_S = 0.1  # a brake's Offboard lasts this long before Hold (hold_afresh)
STOP_AIM_MAX_M = 10.0
"""The farthest a brake's reposition (a vehicle without Offboard, the fallback anchor) aims
from the last good position (issue 19: a spoofed position 1 km away made the stop a
reposition there); PX4 SITL from 4 m/s rests 6.1-6.2 m on."""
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
        How long a stop may take to come to rest (a vehicle braking by repositions: each of
        its two commands) before an anchor is sent from where the vehicle is then. Longer
        than PX4's own brake from cruise: on PX4 SITL Hold from 4 m/s rests after 4.3-6.7 s
        (judged from positions) and the reported speed wanders 0.2-0.3 m/s at rest, so an
        8 s bound sent the anchor once in 16 brakes at 1-4 m/s (``docs/safety.md``).
    brake_lag_s : float
        How far the vehicle runs ahead of its braking trajectory, in seconds of its speed
        (:func:`service.braking.rest_distance`; 0.4 s measured on PX4's SIH quadrotor).
    user_clearance_m : float
        The safety distance: the closest a summon's straight path, or the point where the
        vehicle would come to rest if it braked, may come to the user (horizontally).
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
    stop_confirm_s: float = 12.0
    brake_lag_s: float = 0.4
    user_clearance_m: float = 2.0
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
            "brake_lag_s",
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
        self._queue: deque[_Request] = deque()  # waiting, oldest first (intent_order)
        self._running: _Request | None = None
        self._current: asyncio.Task | None = None
        self._closed = False
        self.brake_commands = 0  # commands sent by stops and hovers to brake (one, normally)
        self._orbit: Intent | None = None  # the circle done last, while nothing else ran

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
        """The intent that runs next, if any."""
        return self._queue[0].intent if self._queue else None

    @property
    def queue(self) -> list[Intent]:
        """Every intent waiting, the next first (at most ``intent_order.QUEUE_LENGTH``)."""
        return [request.intent for request in self._queue]

    @property
    def orbiting(self) -> Intent | None:
        """The circle whose orbit the vehicle is flying now: its command is done once the
        orbit begins, and the orbit goes on until another intent (PX4's Orbit shows as
        POSCTL in MAVSDK, the console names it)."""
        if (
            self._orbit is not None
            and self._running is None
            and self._state.flight_mode == "POSCTL"
        ):
            return self._orbit
        return None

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
        if self._queue:
            self._wake.set()

    async def close(self) -> None:
        """Stop the worker and telemetry, wait for MAVSDK calls in flight, release MAVSDK."""
        if self._closed:
            return
        self._closed = True
        while self._queue:
            self._record(self._queue.popleft(), "failed: the drone adapter closed", 0.0)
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
        admission = admit(intent, running, tuple(self.queue))
        if admission.dropped:
            self._record(new, admission.dropped, 0.0)
            return
        displaced = [r for r in self._queue if any(r.intent is d for d in admission.displaced)]
        for request in displaced:
            self._queue.remove(request)
            self._supersede(request, f"superseded by {intent.action.value}")
        self._queue.append(new)
        if admission.preempt and self._current is not None and not self._current.done():
            self._current.cancel()
        if self._wake is not None:
            self._wake.set()

    async def stop_and_hold(
        self, source: str, timeout: float | None = None
    ) -> CommandRecord | None:
        """The stop: brake to a standstill where the vehicle can and hold there; wait for it.

        A ``stop`` intent from ``source`` through the intent order (it halts a summon, an
        orbit or a climb at once and never cancels a landing), carried out by the brake of
        :meth:`_brake`. Returns its record once the adapter is done with it (``"ok"``: at rest
        and holding; ``"superseded: a land ..."``: a landing goes on), or None if
        ``timeout`` seconds pass first (the brake goes on). Call it on the adapter's loop.
        """
        intent = Intent(Action.STOP, source, reason="stop: brake and hold")
        self.request(intent)
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            record = next((r for r in reversed(self._records) if r.intent is intent), None)
            if record is not None:
                return record
            if deadline is not None and time.monotonic() >= deadline:
                return None
            await asyncio.sleep(0.02)

    # -- the worker --------------------------------------------------------------------------

    async def _worker(self) -> None:
        assert self._wake is not None
        while True:
            await self._wake.wait()
            self._wake.clear()
            while self._queue:
                await self._run(self._queue.popleft())

    async def _run(self, request: _Request) -> None:
        intent = request.intent
        t0 = time.monotonic()
        request.requested = time.time()
        task = asyncio.create_task(self._execute(intent), name=f"drone-{intent.action}")
        self._current, self._running, self._orbit = task, request, None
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
            newest = self._queue[-1].intent.action.value if self._queue else "?"
            result = f"superseded by {newest}"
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
        if intent.action == Action.CIRCLE and result == "ok":
            self._orbit = intent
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
        """Stop and hold: Hold entered afresh, confirmed at a standstill in telemetry.

        **Hold entered from another mode** (:meth:`VehicleLink.hold_afresh`: an instant of
        Offboard with no acceleration asked, then Hold). Entered so, PX4's Hold brakes along
        its own jerk-limited trajectory from the vehicle's state to where that can stop,
        and the instant of Offboard clears the velocity loop's integral, which otherwise
        carries a braking vehicle on past its stop point and then back. Measured on PX4
        SITL against the other ways (``docs/safety.md``, ``python -m bench.brake_bench``):
        it stopped as short as any, without coming back; a reposition to the point the
        vehicle would reach came back 0.5-1.3 m from 3-4 m/s; Hold alone does nothing to a
        goto (a goto runs inside Hold). Always sent, whatever the speed: it also ends a
        climb or a slow orbit.

        If the vehicle refuses Offboard, it brakes by repositions: to the point where its
        trajectory stops within its limits (:meth:`_brake_by_reposition`), then where it
        turns. Done when slower than ``settled_speed_m_s``; if that has not happened
        within ``stop_confirm_s``, a reposition to where it is then (counted in
        :attr:`brake_commands`, as every command of a brake).
        """
        if self._state.flight_mode == "LAND":
            return  # landing is already the safest way to stop
        if not self._state.in_air:
            # On the ground, or a take-off starting (telemetry lags it: MAVSDK sees arming
            # and the mode with the 1 Hz heartbeat): a plain Hold ends a take-off and does
            # nothing on the ground. Never Offboard there: its hover thrust would lift.
            self.brake_commands += 1
            await self._call("hold", lambda a: a.hold())
            return
        if self._link.global_position is None:
            raise _Failed("the vehicle has not reported its position yet")
        bound, settled = self.settings.stop_confirm_s, self.settings.settled_speed_m_s
        course = self._course()  # before anything changes it
        try:  # always a command: a climb (take-off) or a slow orbit is stopped too
            self.brake_commands += 1
            await self._link.hold_afresh(OFFBOARD_INSTANT_S)
        except LinkError as error:
            if not self._state.connected:
                raise _Failed(str(error)) from None
            log.warning("drone: %s; braking by reposition instead", error)
            if course is not None:
                await self._brake_by_reposition(*course)
            else:
                self.brake_commands += 1
                await self._reposition(self._link.global_position)  # type: ignore[arg-type]
        attempt = 0
        while True:
            try:
                await self._link.wait_until(lambda _: self._speed() < settled, "standstill", bound)
                return
            except LinkError as error:
                if not self._state.connected:
                    raise _Failed(str(error)) from None
            attempt += 1
            log.warning("drone: not at rest %.0f s into a stop (%d); holding here", bound, attempt)
            here = self._course()
            anchor = self._rest_point(*here) if here else self._link.global_position
            assert anchor is not None
            self.brake_commands += 1
            await self._reposition(anchor)

    async def _brake_by_reposition(
        self, direction: tuple[float, float], speed: float, along: float
    ) -> None:
        """Brake with repositions (a vehicle without Offboard): to where PX4's trajectory
        comes to rest from ``speed`` and acceleration ``along`` within its limits
        (MPC_ACC_HOR, MPC_JERK_AUTO read from the vehicle; the shortest stop they allow, a
        point nearer makes it turn back), then, once it no longer moves on along its
        course, to where it is (it runs ahead of its trajectory while braking)."""
        self.brake_commands += 1
        await self._reposition(self._rest_point(direction, speed, along))
        try:
            turned = self._no_longer_ahead(direction)
            await self._link.wait_until(turned, "the turn", self.settings.stop_confirm_s)
        except LinkError as error:
            if not self._state.connected:
                raise _Failed(str(error)) from None
        here = self._course()
        anchor = self._rest_point(*here) if here else self._link.global_position
        assert anchor is not None
        self.brake_commands += 1
        await self._reposition(anchor)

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

        def rest_gap() -> float:
            """How far from the user the vehicle would come to rest if it braked now."""
            rest = self.predicted_rest()
            if user is None or rest is None:
                return math.inf
            return math.hypot(rest[0] - user[0], rest[1] - user[1])

        clearance = self.settings.user_clearance_m
        await self._wait_until(
            lambda s: arrived(s) or rest_gap() < clearance,
            f"arrival at {tuple(round(c, 1) for c in target)}",
        )
        gap = rest_gap()
        if gap < clearance and not arrived(self._state):
            # It comes on faster than it can stop short of the user (the user's own
            # summon never does: the aim is summon_stop_distance_m short and PX4 slows into
            # it; a vehicle or a person that does not behave might).
            await self._brake(intent)
            raise _Failed(
                f"braked: it would have come to rest {gap:.1f} m from the user "
                f"(safety distance {clearance:g} m)"
            )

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

    def _no_longer_ahead(self, course: tuple[float, float]) -> Callable[[DroneState], bool]:
        """A condition: the velocity along ``course`` (a unit vector north, east) is below
        ``settled_speed_m_s``: the vehicle has reached the furthest point of its stop."""

        def turned(_: DroneState) -> bool:
            velocity = self._link.velocity_ned
            if velocity is None:
                return False
            along = velocity[0] * course[0] + velocity[1] * course[1]
            return along < self.settings.settled_speed_m_s

        return turned

    @property
    def braking_limits(self) -> BrakingLimits:
        """The vehicle's trajectory limits as read at connect (PX4's defaults until then)."""
        return BrakingLimits.from_parameters(self._link.parameters)

    def _course(self) -> tuple[tuple[float, float], float, float] | None:
        """The horizontal course now: unit direction (north, east), speed and acceleration
        along it; None when slower than ``settled_speed_m_s`` (nothing to brake)."""
        velocity = self._link.velocity_ned
        if velocity is None:
            return None
        speed = math.hypot(velocity[0], velocity[1])
        if speed < self.settings.settled_speed_m_s:
            return None
        direction = (velocity[0] / speed, velocity[1] / speed)
        acceleration = self._link.acceleration_ned() or (0.0, 0.0)
        along = acceleration[0] * direction[0] + acceleration[1] * direction[1]
        return direction, speed, along

    def _rest_point(self, direction: tuple[float, float], speed: float, along: float) -> Geo:
        """Where PX4's trajectory comes to rest from ``speed`` and acceleration ``along``
        (WGS84, at the current altitude), at most :data:`STOP_AIM_MAX_M` from the last good
        position: the brake's aim."""
        position = self._link.global_position
        assert position is not None
        ahead = rest_distance(speed, along, self.braking_limits, lag_s=0.0)
        rest = FieldFrame(position).to_global((direction[0] * ahead, direction[1] * ahead, 0.0))
        # A brake never aims far from the last good position, whatever telemetry says
        return self._link.near_last_good(rest, STOP_AIM_MAX_M)

    def predicted_rest(self) -> Ned | None:
        """Where the vehicle would come to rest if it braked now (field frame, its height):
        the trajectory's stop plus ``brake_lag_s`` of its speed. None without a position."""
        here = self._state.field_ned
        if here is None:
            return None
        course = self._course()
        if course is None:
            return here
        (dn, de), speed, along = course
        ahead = rest_distance(speed, along, self.braking_limits, self.settings.brake_lag_s)
        return (here[0] + dn * ahead, here[1] + de * ahead, here[2])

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
