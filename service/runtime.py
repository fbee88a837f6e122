"""The running service: Zenoh in, decisions through the safety gate, intents to the drone.

Threads and loops: Zenoh delivers joint frames on its own threads; the hub (thread-safe)
turns them into decisions there. Everything after that, the safety gate, the drone adapter
(MAVSDK, asyncio) and the live event stream, runs on one asyncio loop: decisions are handed
over with ``call_soon_threadsafe``, so the gate's state is only touched from the loop.
A stop (REST or Zenoh) goes the same way and always reaches the drone.

The live event stream (:meth:`Service.listen`, served as ``GET /events``, read by the
operator's console): one bounded queue per listener, filled on the loop; a full queue loses
its oldest event, so a slow browser never holds the service up. Event types (each a dict
with ``"type"``; ``docs/console.md`` has their fields and measured rates):

=============  ============================================================================
``decision``   every decision of every user (one a window: 8.4 a second per user measured)
``intent``     every intent handed to the drone
``refusal``    every decision the safety gate refused, with its :class:`~service.types.Refusal`
``command``    every :class:`~service.types.CommandRecord` the drone adapter makes (the acks)
``status``     :data:`STATUS_HZ` a second: drone state, running/waiting intent, control, streams
``skeleton``   a user's joints, decimated to :data:`SKELETON_HZ` a second per user
``view``       a tracker put an annotated frame (``GET /view/<user>``), at most
               :data:`VIEW_HZ` a second per user
=============  ============================================================================

Skeletons, views and status snapshots are made only while someone listens: the per-frame
cost with nobody listening is one truth test, with a listener one clock read per frame
and one JSON decode per skeleton sent.
"""

from __future__ import annotations

import asyncio
import logging
import threading
import time
from collections import deque
from dataclasses import asdict
from typing import Any

import numpy as np

from contract import keys
from contract.payload import PayloadError, decision_to_dict, decode_frame
from contract.session import make_config
from recogniser.joints import JOINTS
from recogniser.model import BehaviourModel
from recogniser.pipeline import RecogniserConfig
from recogniser.types import NO_GESTURE, Decision

from .drone import Drone, DroneSettings
from .hub import StreamHub
from .library import train
from .safety import SafetyGate, SafetySettings
from .settings import ServiceSettings
from .types import CommandRecord, Intent, Refusal
from .zenoh_bridge import ZenohBridge

TICK_S = 0.2  # how often stalled streams are checked
STATUS_HZ = 10.0  # status snapshots a second on the live stream (the console's drone view)
SKELETON_HZ = 10.0  # skeleton events a second per user (frames come at 30 a second)
VIEW_HZ = 10.0  # annotated-frame notices a second per user, at most
QUEUE_SIZE = 1000  # events a listener may lag behind before it loses the oldest
VEHICLE_REFUSALS = frozenset(
    {
        Refusal.ALREADY_IN_THE_AIR,
        Refusal.NOT_IN_THE_AIR,
        Refusal.NO_POSITION,
        Refusal.GEOFENCE,
        Refusal.USER_OUTSIDE_GEOFENCE,
        Refusal.HEIGHT,
        Refusal.TOO_CLOSE_TO_THE_USER,
    }
)
"""Refusals of a recognised behaviour the vehicle cannot do now, once per run: logged."""
BRAKE_ON_EXIT_S = 10.0  # the longest a stopping service waits for the drone's stop

log = logging.getLogger(__name__)


def enrolled(model: BehaviourModel, settings: ServiceSettings) -> dict[str, BehaviourModel]:
    """Per enrolled user, ``model`` with their examples (``settings.enrolments``, optional)."""
    if settings.enrolments is None:
        return {}
    from contract.enrolment import load_folder
    from recogniser.enrolment import with_examples

    models = {user: with_examples(model, e) for user, e in load_folder(settings.enrolments).items()}
    log.info("enrolled users: %s", ", ".join(sorted(models)) or "none")
    return models


class Service:
    """One service instance; ``async with Service(settings) as service: ...``."""

    def __init__(
        self,
        settings: ServiceSettings,
        model: BehaviourModel | None = None,
        config: RecogniserConfig | None = None,
    ):
        self.settings = settings
        if model is None or config is None:
            model, config = train(settings.library, settings.recogniser)
        trackers_known = isinstance(settings.zenoh_trackers, dict) and bool(settings.zenoh_trackers)
        self.hub = StreamHub(
            model,
            config,
            max_users=settings.max_users,
            max_users_per_tracker=settings.max_users_per_tracker if trackers_known else None,
            owner=settings.tracker_of,
            on_forget=self._forget_user,
            controller=lambda: self.gate.controller,
            enrolled=enrolled(model, settings),
        )
        self.gate = SafetyGate(
            SafetySettings(
                max_gap_s=config.max_gap,
                stall_s=settings.stall_s,
                max_height_m=settings.max_height_m,
                geofence_radius_m=settings.geofence_radius_m,
                safety_distance_m=settings.safety_distance_m,
                summon_stop_distance_m=settings.summon_stop_distance_m,
                takeoff_height_m=settings.takeoff_height_m,
                orbit_radius_m=settings.orbit_radius_m,
                user_position_ned=settings.user_position_ned,
                gesture_control=settings.gesture_control,
            )
        )
        self.drone: Drone | None = None
        if settings.drone_url:
            self.drone = Drone(
                settings.drone_url,
                DroneSettings(
                    takeoff_height_m=settings.takeoff_height_m,
                    orbit_radius_m=settings.orbit_radius_m,
                    user_clearance_m=settings.safety_distance_m,
                    field_origin=settings.field_origin,
                    identity=settings.vehicle_identity(),
                    link_loss=settings.vehicle_link_loss(),
                ),
                on_command=self._command_done,
            )
        self.started = time.time()
        # Wall seconds from a decision's arrival to the intent being handed to the drone.
        self.intent_latency_s: deque[float] = deque(maxlen=1000)
        self.intents: deque[dict] = deque(maxlen=200)
        self._listeners: set[asyncio.Queue] = set()
        self._loop: asyncio.AbstractEventLoop | None = None
        self._bridge: ZenohBridge | None = None
        self._tick: asyncio.Task | None = None
        self._status: asyncio.Task | None = None
        # Per user: when the next skeleton / view notice is due (monotonic), and the views.
        self._skeleton_due: dict[str, float] = {}
        self._view_due: dict[str, float] = {}
        self._views: dict[str, tuple[int, bytes]] = {}  # user -> (sequence number, JPEG)
        self._views_lock = threading.Lock()  # Zenoh threads write, the loop reads
        self.views_dropped = 0

    async def __aenter__(self) -> Service:
        self._loop = asyncio.get_running_loop()
        if self.drone is not None:
            await self.drone.start()
        zenoh_config = make_config(
            self.settings.zenoh_mode,
            self.settings.zenoh_listen,
            self.settings.zenoh_connect,
            credentials=self.settings.zenoh_credentials(),
            policy=self.settings.zenoh_policy(),
        )
        self._bridge = ZenohBridge(
            self.hub,
            zenoh_config,
            on_decision=self._from_zenoh,
            on_stop=self._stop_from_zenoh,
            on_frame=self._frame_from_zenoh,
            on_view=self._view_from_zenoh,
        )
        self._bridge.__enter__()
        self._tick = asyncio.create_task(self._watch_streams())
        self._status = asyncio.create_task(self._report_status())
        return self

    async def __aexit__(self, *exc) -> None:
        for task in (self._tick, self._status):
            if task is not None:
                task.cancel()
        if self._bridge is not None:
            self._bridge.__exit__(None, None, None)
        if self.drone is not None:
            await self.drone.close()

    # -- events in ---------------------------------------------------------------------------

    def _from_zenoh(
        self, user: str, decision: Decision, user_ned: tuple[float, float, float] | None
    ) -> None:
        """Zenoh thread: hand the decision to the loop (never touch the gate here)."""
        if self._loop is not None and not self._loop.is_closed():
            self._loop.call_soon_threadsafe(
                self.on_decision, user, decision, user_ned, time.monotonic()
            )

    def _stop_from_zenoh(self, source: str) -> None:
        if self._loop is not None and not self._loop.is_closed():
            self._loop.call_soon_threadsafe(self.stop, source)

    def on_decision(
        self,
        user: str,
        decision: Decision,
        user_ned: tuple[float, float, float] | None = None,
        arrived: float | None = None,
    ) -> Intent | None:
        """Loop: publish the decision to listeners, pass it through the gate, maybe fly."""
        self._publish({"type": "decision", **decision_to_dict(user, decision, user_ned)})
        if decision.changed:
            log.info("%s: %s (confidence %.2f)", user, decision.behaviour, decision.confidence)
        state = self.drone.state if self.drone is not None else None
        intent = self.gate.on_decision(user, decision, time.monotonic(), state, user_ned)
        if intent is not None:
            self._request(intent)
            if arrived is not None:
                self.intent_latency_s.append(time.monotonic() - arrived)
        elif self._listeners:  # every None from the gate is a counted refusal
            refusal = self.gate.last_refusal
            self._publish(
                {
                    "type": "refusal",
                    "user": user,
                    "refusal": refusal.value if refusal is not None else None,
                    "why": self.gate.last_refusal_words,
                    # A behaviour the drone could not do now (its run's one chance): the
                    # console logs it beside the commands, as refused.
                    "final": refusal in VEHICLE_REFUSALS,
                    "behaviour": decision.behaviour,
                    "time": decision.time,
                    "wall_time": time.time(),
                }
            )
        return intent

    def stop(self, source: str) -> Intent:
        """The stop that always works: gesture control off, the drone holds."""
        intent = self.gate.stop(source)
        self._request(intent)
        return intent

    async def brake_before_exit(self, timeout_s: float = BRAKE_ON_EXIT_S) -> str:
        """The service is going (SIGTERM, SIGINT): stop the drone first, and return once the
        stop is done or ``timeout_s`` has passed (its result, or why nothing was done).

        A vehicle in the air is braked to a hold with the stop that always works (gesture
        control off; a land under way goes on); then the autopilot's own link-loss failsafe
        (set at connect) holds, then lands, once the service is gone. Issue 19: on SIGTERM
        the service exited in 0.62 s and the drone flew on to its summon target.
        """
        drone = self.drone
        if drone is None or not drone.state.connected or not drone.state.in_air:
            return "nothing to stop: no vehicle in the air"
        intent = self.stop("shutdown")
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            for record in reversed(drone.commands):
                if record.intent is intent:
                    log.info("stopping: the drone's stop %s (%.1f s)", record.result,
                             record.duration_s)  # fmt: skip
                    return record.result
            await asyncio.sleep(0.05)
        log.warning("stopping: the drone's stop not done within %.0f s", timeout_s)
        return f"not done within {timeout_s:g} s"

    def request(self, intent: Intent) -> None:
        """An explicit command (e.g. REST "land now"), bypassing gestures but not logging."""
        self._request(intent)

    def _request(self, intent: Intent) -> None:
        record = {"time": time.time(), **asdict(intent)}
        log.info("intent: %s from %s (%s)", intent.action, intent.source, intent.reason)
        self.intents.append(record)
        self._publish({"type": "intent", **record})
        if self.drone is not None:
            self.drone.request(intent)

    def _forget_user(self, user: str) -> None:
        """The hub forgot ``user`` (any thread): so does every per-user map here, and the
        gate (on the loop). With the console open, a flood of new user names used to grow
        ``_skeleton_due`` for ever (+10.3 MB in 240 s)."""
        self._skeleton_due.pop(user, None)
        self._view_due.pop(user, None)
        with self._views_lock:
            self._views.pop(user, None)
        if self._loop is not None and not self._loop.is_closed():
            self._loop.call_soon_threadsafe(self.gate.forget, user)

    def _prune(self) -> None:
        """Loop, every tick: drop what any per-user map still holds of users the hub does
        not track (a frame racing its user's eviction may have re-added one)."""
        tracked = set(self.hub.users())
        for table in (self._skeleton_due, self._view_due):
            for user in [u for u in list(table) if u not in tracked]:
                table.pop(user, None)
        with self._views_lock:
            for user in [u for u in self._views if u not in tracked]:
                del self._views[user]
        self.gate.forget_all_but(tracked)

    async def _watch_streams(self) -> None:
        while True:
            await asyncio.sleep(TICK_S)
            self.hub.evict_idle()  # users silent for the hub's timeout count as never seen
            self._prune()
            stalled = {user: self.hub.seconds_since_frame(user) for user in self.hub.users()}
            state = self.drone.state if self.drone is not None else None
            intent = self.gate.on_tick(time.monotonic(), stalled, state)
            if intent is not None:
                self._request(intent)

    def _frame_from_zenoh(self, user: str, payload: bytes) -> None:
        """Zenoh thread, every frame: a skeleton event when one is due for ``user``.

        Unlocked on purpose: two Zenoh threads racing here cost at most one extra skeleton.
        """
        if not self._listeners or self._loop is None or self._loop.is_closed():
            return
        now = time.monotonic()
        due = self._skeleton_due.get(user)
        if due is None:
            if self.hub.seconds_since_frame(user) == float("inf"):
                return  # a user the hub turned away: nothing kept for it
            due = 0.0
        if now < due:
            return
        # Advance by one period (not from now), so 30 frames/s give 10 skeletons/s, not 7.5;
        # after a pause, catch up by half a period at most.
        period = 1.0 / SKELETON_HZ
        self._skeleton_due[user] = max(due + period, now - period / 2)
        try:
            frame = decode_frame(payload)
        except PayloadError:
            return  # the hub has counted it
        joints = {
            name: None if np.isnan(p).any() else [round(float(c), 3) for c in p]
            for name, p in zip(JOINTS, frame.positions, strict=True)
        }
        event = {
            "type": "skeleton",
            "user": user,
            "time": frame.time,
            "joints": joints,
            "user_ned": list(frame.user_ned) if frame.user_ned is not None else None,
        }
        self._loop.call_soon_threadsafe(self._publish, event)

    def _view_from_zenoh(self, user: str, payload: bytes) -> None:
        """Zenoh thread: keep a tracker's annotated frame (a JPEG) and say so, decimated."""
        tracked = self.hub.seconds_since_frame(user) != float("inf")
        with self._views_lock:
            bad = len(payload) > keys.MAX_VIEW_BYTES or not payload.startswith(keys.JPEG_MAGIC)
            # Only a tracked user's view is kept (names that send no joints cannot fill it)
            if (
                bad
                or not tracked
                or (user not in self._views and len(self._views) >= self.settings.max_users)
            ):
                self.views_dropped += 1
                return
            sequence = self._views[user][0] + 1 if user in self._views else 1
            self._views[user] = (sequence, payload)
        now = time.monotonic()
        due = self._view_due.get(user, 0.0)
        if not self._listeners or now < due:
            return
        period = 1.0 / VIEW_HZ  # advanced as the skeletons' is (_frame_from_zenoh)
        self._view_due[user] = max(due + period, now - period / 2)
        if self._loop is not None and not self._loop.is_closed():
            event = {"type": "view", "user": user, "sequence": sequence, "bytes": len(payload)}
            self._loop.call_soon_threadsafe(self._publish, event)

    def view(self, user: str) -> tuple[int, bytes] | None:
        """The newest annotated frame a tracker put for ``user``: (sequence number, JPEG)."""
        with self._views_lock:
            return self._views.get(user)

    def _command_done(self, record: CommandRecord) -> None:
        """Loop (the drone adapter's worker): one command's result, for the command log."""
        if self._listeners:
            self._publish({"type": "command", **asdict(record)})

    # -- events out --------------------------------------------------------------------------

    def listen(self) -> asyncio.Queue:
        """A queue of live events (the module docstring lists them) for one listener."""
        queue: asyncio.Queue = asyncio.Queue(maxsize=QUEUE_SIZE)
        self._listeners.add(queue)
        return queue

    def unlisten(self, queue: asyncio.Queue) -> None:
        self._listeners.discard(queue)

    def end_listeners(self) -> None:
        """Tell every listener the stream is over (a ``None`` in its queue): an open
        ``/events`` response ends, so the REST server can shut down without waiting on it."""
        for queue in list(self._listeners):
            if queue.full():
                queue.get_nowait()
            queue.put_nowait(None)

    def _publish(self, event: dict) -> None:
        for queue in list(self._listeners):
            if queue.full():  # a slow dashboard loses old events, never blocks the service
                queue.get_nowait()
            queue.put_nowait(event)

    async def _report_status(self) -> None:
        """:data:`STATUS_HZ` status events a second while anyone listens (drift-free)."""
        period = 1.0 / STATUS_HZ
        due = time.monotonic()
        while True:
            due += period
            now = time.monotonic()
            if due < now - period:  # the loop was held up: do not burst to catch up
                due = now
            await asyncio.sleep(max(0.0, due - now))
            if self._listeners:
                self._publish(self.status())

    def status(self) -> dict[str, Any]:
        """The service at a glance: drone, the intent running and waiting, control, streams."""
        drone = self.drone
        running = drone.running if drone is not None else None
        waiting = drone.waiting if drone is not None else None
        queue = drone.queue if drone is not None else []
        orbiting = drone.orbiting if drone is not None else None
        return {
            "type": "status",
            "time": time.time(),
            "drone": asdict(drone.state) if drone is not None else None,
            "running": asdict(running) if running is not None else None,
            "waiting": asdict(waiting) if waiting is not None else None,
            "queue": [asdict(intent) for intent in queue],
            "orbiting": asdict(orbiting) if orbiting is not None else None,
            "control": {"gesture_control": self.gate.enabled, "controller": self.gate.controller},
            "streams": {user: self.hub.seconds_since_frame(user) for user in self.hub.users()},
            "refusals": {reason.value: n for reason, n in self.gate.counters.items()},
        }

    def snapshot(self) -> dict[str, Any]:
        """What a new listener starts from (the ``hello`` event): settings the console
        draws with, the current decisions, the recent intents and commands, the status."""
        s = self.settings
        decisions = {}
        for user in self.hub.users():
            decision = self.hub.current(user)
            if decision is not None:
                decisions[user] = decision_to_dict(user, decision, self.hub.user_position(user))
        commands = self.drone.commands if self.drone is not None else []
        with self._views_lock:
            views = {user: sequence for user, (sequence, _) in self._views.items()}
        return {
            "type": "hello",
            "time": time.time(),
            "started": self.started,
            "behaviours": list(self.hub.model.classes),
            "no_gesture": NO_GESTURE,
            "joints": list(JOINTS),
            "drone_configured": self.drone is not None,
            "token_configured": bool(s.token),
            "settings": {
                "geofence_radius_m": s.geofence_radius_m,
                "user_position_ned": list(s.user_position_ned),
                "max_height_m": s.max_height_m,
                "enter_threshold": self.hub.config.enter_threshold,
                "orbit_radius_m": s.orbit_radius_m,
                "summon_stop_distance_m": s.summon_stop_distance_m,
                "safety_distance_m": s.safety_distance_m,
                "stall_s": s.stall_s,
            },
            "rates_hz": {"status": STATUS_HZ, "skeleton": SKELETON_HZ, "view": VIEW_HZ},
            "decisions": decisions,
            "views": views,
            "intents": list(self.intents)[-50:],
            "commands": [asdict(c) for c in commands[-50:]],
            "status": self.status(),
        }

    def metrics(self) -> dict[str, Any]:
        latencies = np.array(self.intent_latency_s) * 1e3
        hub = self.hub.metrics
        return {
            "uptime_s": time.time() - self.started,
            "frames_in": hub.frames_in,
            "frames_accepted": hub.frames_accepted,
            "frames_dropped": hub.frames_dropped,
            "frames_rejected": self.hub.rejected_frames(),
            "dropped_by_kind": dict(hub.dropped_by_kind),
            "rejected_by_reason": dict(hub.rejected_by_reason),
            "users_evicted": hub.users_evicted,
            "decisions": hub.decisions,
            "last_error": hub.last_error,
            "intents": len(self.intents),
            "views_dropped": self.views_dropped,
            "gate_refusals": dict(self.gate.counters),
            "decision_to_intent_ms": {
                "count": int(latencies.size),
                "median": float(np.median(latencies)) if latencies.size else None,
                "p99": float(np.percentile(latencies, 99)) if latencies.size else None,
            },
        }
