"""The drone adapter: the one place that owns the ``mavsdk`` link (style rule 4).

The rest of the service speaks in :class:`Intent` s (take off, land, hover, summon, circle,
stop) and reads a :class:`DroneState`; this module turns intents into MAVSDK calls and
telemetry into state. The model:

* **One worker, newest intent wins.** :meth:`Drone.request` never blocks. One worker task
  carries out intents one at a time; an intent still waiting when a newer one arrives is
  dropped and recorded ``"superseded"``. A ``"stop"`` preempts: it cancels the running action
  (recorded ``"superseded"``) and the vehicle is told to hold at once.
* **Actions finish in telemetry, not at the acknowledgement.** ``take_off`` is done at the
  take-off height, ``summon`` when the vehicle has stopped near the target, ``land`` when it
  is on the ground and disarmed, ``circle`` once the orbit has begun, ``hover`` / ``stop``
  once Hold is accepted.
* **Nothing escapes the worker.** MAVSDK errors, timeouts and a dropped link become a
  ``"failed: <why>"`` record; refusals the adapter can tell in advance (summon on the ground)
  are ``"refused: <why>"``.
* **The link heals itself.** MAVSDK keeps listening on the URL; when the vehicle's heartbeats
  stop (MAVSDK notices ~3 s later) ``state.connected`` turns False, and True again when the
  same system is heard again.

The MAVSDK plumbing (connection, telemetry, calls one at a time) is
:class:`service.vehicle_link.VehicleLink`; a stop's Hold always goes out after the command in
flight and never before it.

>>> drone = Drone("udpin://0.0.0.0:14540")  # doctest: +SKIP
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

from .geodesy import global_to_ned, ned_to_global
from .types import Action, CommandRecord, DroneState, Intent
from .vehicle_link import LinkError, VehicleLink

log = logging.getLogger(__name__)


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
        ...moving slower than this.
    height_tolerance_m : float
        Take-off is done within this of the height.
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
    height_tolerance_m: float = 0.3
    history: int = 200

    def __post_init__(self) -> None:
        for name in (
            "takeoff_height_m",
            "orbit_radius_m",
            "orbit_speed_m_s",
            "command_timeout_s",
            "action_timeout_s",
            "arrive_tolerance_m",
            "settled_speed_m_s",
            "height_tolerance_m",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"DroneSettings.{name} must be a positive number, got {value}")
        if self.history < 1:
            raise ValueError(f"DroneSettings.history must be >= 1, got {self.history}")


class _Failed(Exception):
    """An action that cannot complete; its message becomes ``"failed: <message>"``."""


class _Refused(Exception):
    """An action that makes no sense in the vehicle's state: ``"refused: <message>"``."""


class Drone:
    """One vehicle over MAVSDK, driven by :class:`Intent` s.

    Parameters
    ----------
    url : str
        MAVSDK connection URL, e.g. ``"udpin://0.0.0.0:14540"``.
    settings : DroneSettings, optional

    Attributes
    ----------
    url : str
    settings : DroneSettings
    """

    def __init__(self, url: str, settings: DroneSettings | None = None):
        self.url = url
        self.settings = settings if settings is not None else DroneSettings()
        self._link = VehicleLink(url, self.settings.command_timeout_s)
        self._state = self._link.state
        self._records: deque[CommandRecord] = deque(maxlen=self.settings.history)
        self._started = False
        self._loop: asyncio.AbstractEventLoop | None = None
        self._loop_thread: int | None = None
        self._tasks: list[asyncio.Task] = []
        self._wake: asyncio.Event | None = None
        self._pending_stop: tuple[Intent, float] | None = None
        self._pending: tuple[Intent, float] | None = None
        self._current: asyncio.Task | None = None
        self._closed = False

    # -- public API --------------------------------------------------------------------------

    @property
    def state(self) -> DroneState:
        """A snapshot of the vehicle's state (a copy: it does not change under you)."""
        return replace(self._state)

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
        if self._pending_stop is not None or self._pending is not None:
            self._wake.set()

    async def close(self) -> None:
        """Stop the worker and telemetry, wait for MAVSDK calls in flight, release MAVSDK."""
        if self._closed:
            return
        self._closed = True
        for pending in (self._pending_stop, self._pending):
            if pending is not None:
                self._record(pending[0], pending[1], "failed: the drone adapter closed", 0.0)
        self._pending_stop = self._pending = None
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

        Newest wins: an intent not yet started is replaced (recorded ``"superseded"``). A
        ``"stop"`` also cancels the running action and runs next. Safe to call from another
        thread (it hops onto the event loop).
        """
        if not isinstance(intent, Intent):
            raise TypeError(f"request() takes an Intent, got {type(intent).__name__}")
        loop = self._loop
        if loop is not None and threading.get_ident() != self._loop_thread:
            loop.call_soon_threadsafe(self.request, intent)
            return
        if self._closed:
            self._record(intent, time.time(), "failed: the drone adapter is closed", 0.0)
            return
        now = time.time()
        if intent.action == Action.STOP:
            for pending in (self._pending_stop, self._pending):
                if pending is not None:
                    self._supersede(pending)
            self._pending = None
            self._pending_stop = (intent, now)
            if self._current is not None and not self._current.done():
                self._current.cancel()
        else:
            if self._pending is not None:
                self._supersede(self._pending)
            self._pending = (intent, now)
        if self._wake is not None:
            self._wake.set()

    # -- the worker --------------------------------------------------------------------------

    async def _worker(self) -> None:
        assert self._wake is not None
        while True:
            await self._wake.wait()
            self._wake.clear()
            while True:
                if self._pending_stop is not None:
                    (intent, _), self._pending_stop = self._pending_stop, None
                elif self._pending is not None:
                    (intent, _), self._pending = self._pending, None
                else:
                    break
                await self._run(intent)

    async def _run(self, intent: Intent) -> None:
        started, t0 = time.time(), time.monotonic()
        task = asyncio.create_task(self._execute(intent), name=f"drone-{intent.action}")
        self._current = task
        try:
            await asyncio.wait({task})
        except asyncio.CancelledError:  # the adapter is closing
            task.cancel()
            await asyncio.gather(task, return_exceptions=True)
            self._record(intent, started, "failed: the drone adapter closed", 0.0)
            raise
        finally:
            self._current = None
        if task.cancelled():
            result = "superseded"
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
        self._record(intent, started, result, duration)
        log.info("drone: %s from %s -> %s (%.2f s)", intent.action, intent.source, result, duration)

    def _supersede(self, pending: tuple[Intent, float]) -> None:
        intent, requested = pending
        self._record(intent, requested, "superseded", time.time() - requested)

    def _record(self, intent: Intent, started: float, result: str, duration: float) -> None:
        self._records.append(CommandRecord(started, intent, result, duration))

    async def _execute(self, intent: Intent) -> None:
        if not self._link.ready:
            raise _Failed("not connected to the vehicle")
        action = {
            Action.TAKE_OFF: self._take_off,
            Action.LAND: self._land,
            Action.HOVER: self._hover,
            Action.SUMMON: self._summon,
            Action.CIRCLE: self._circle,
            Action.STOP: self._hover,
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
            return (
                s.relative_altitude_m is not None
                and abs(s.relative_altitude_m - height) < tolerance
                and self._link.velocity_ned is not None
                and abs(self._link.velocity_ned[2]) < settled
            )

        await self._wait_until(reached, f"the take-off height {height:.1f} m")

    async def _land(self, intent: Intent) -> None:
        if not self._state.armed and not self._state.in_air:
            raise _Refused("on the ground already")
        await self._call("land", lambda a: a.land())
        await self._wait_until(
            lambda s: not s.in_air and not s.armed, "touchdown and disarm after landing"
        )

    async def _hover(self, intent: Intent) -> None:
        await self._call("hold", lambda a: a.hold())

    async def _summon(self, intent: Intent) -> None:
        if intent.target_ned is None:
            raise _Refused("summon needs a target (target_ned)")
        if not all(math.isfinite(c) for c in intent.target_ned):
            raise _Refused(f"summon target {intent.target_ned} is not finite")
        if not self._state.in_air:
            raise _Refused("not in the air")
        home = self._state.home
        if home is None:
            raise _Failed("the vehicle has not reported its home position yet")
        target = intent.target_ned
        lat, lon, alt = ned_to_global(home, target)
        await self._call("goto_location", lambda a: a.goto_location(lat, lon, alt, math.nan))
        tolerance, settled = self.settings.arrive_tolerance_m, self.settings.settled_speed_m_s

        def arrived(_: DroneState) -> bool:
            position, velocity = self._link.global_position, self._link.velocity_ned
            if position is None or velocity is None:
                return False
            here = global_to_ned(home, position)
            return math.dist(here, target) < tolerance and math.hypot(*velocity) < settled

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
        # PX4's Orbit is reported by MAVSDK as POSCTL (it has no orbit flight mode).
        await self._wait_until(
            lambda s: s.flight_mode == "POSCTL",
            "the orbit to begin",
            self.settings.command_timeout_s,
        )

    # -- plumbing ------------------------------------------------------------------------------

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


__all__ = ["Drone", "DroneSettings"]
