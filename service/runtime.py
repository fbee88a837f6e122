"""The running service: Zenoh in, decisions through the safety gate, intents to the drone.

Threads and loops: Zenoh delivers joint frames on its own threads; the hub (thread-safe)
turns them into decisions there. Everything after that, the safety gate, the drone adapter
(MAVSDK, asyncio) and the live event stream, runs on one asyncio loop: decisions are handed
over with ``call_soon_threadsafe``, so the gate's state is only touched from the loop.
A stop (REST or Zenoh) goes the same way and always reaches the drone.
"""

from __future__ import annotations

import asyncio
import logging
import time
from collections import deque
from dataclasses import asdict
from typing import Any

import numpy as np

from contract.payload import decision_to_dict
from contract.session import make_config
from recogniser.model import BehaviourModel
from recogniser.pipeline import RecogniserConfig
from recogniser.types import Decision

from .drone import Drone, DroneSettings
from .hub import StreamHub
from .library import train
from .safety import SafetyGate, SafetySettings
from .settings import ServiceSettings
from .types import Intent
from .zenoh_bridge import ZenohBridge

TICK_S = 0.2  # how often stalled streams are checked

log = logging.getLogger(__name__)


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
            model, config = train(settings.library)
        self.hub = StreamHub(model, config, max_users=settings.max_users)
        self.gate = SafetyGate(
            SafetySettings(
                min_confidence=settings.min_confidence,
                dwell_s=settings.dwell_s,
                stall_s=settings.stall_s,
                max_height_m=settings.max_height_m,
                geofence_radius_m=settings.geofence_radius_m,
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
                    field_origin=settings.field_origin,
                ),
            )
        self.started = time.time()
        # Wall seconds from a decision's arrival to the intent being handed to the drone.
        self.intent_latency_s: deque[float] = deque(maxlen=1000)
        self.intents: deque[dict] = deque(maxlen=200)
        self._listeners: set[asyncio.Queue] = set()
        self._loop: asyncio.AbstractEventLoop | None = None
        self._bridge: ZenohBridge | None = None
        self._tick: asyncio.Task | None = None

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
            self.hub, zenoh_config, on_decision=self._from_zenoh, on_stop=self._stop_from_zenoh
        )
        self._bridge.__enter__()
        self._tick = asyncio.create_task(self._watch_streams())
        return self

    async def __aexit__(self, *exc) -> None:
        if self._tick is not None:
            self._tick.cancel()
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
        return intent

    def stop(self, source: str) -> Intent:
        """The stop that always works: gesture control off, the drone holds."""
        intent = self.gate.stop(source)
        self._request(intent)
        return intent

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

    async def _watch_streams(self) -> None:
        while True:
            await asyncio.sleep(TICK_S)
            self.hub.evict_idle()  # users silent for the hub's timeout count as never seen
            stalled = {user: self.hub.seconds_since_frame(user) for user in self.hub.users()}
            state = self.drone.state if self.drone is not None else None
            intent = self.gate.on_tick(time.monotonic(), stalled, state)
            if intent is not None:
                self._request(intent)

    # -- events out --------------------------------------------------------------------------

    def listen(self) -> asyncio.Queue:
        """A queue of live events (decisions and intents) for one dashboard connection."""
        queue: asyncio.Queue = asyncio.Queue(maxsize=1000)
        self._listeners.add(queue)
        return queue

    def unlisten(self, queue: asyncio.Queue) -> None:
        self._listeners.discard(queue)

    def _publish(self, event: dict) -> None:
        for queue in list(self._listeners):
            if queue.full():  # a slow dashboard loses old events, never blocks the service
                queue.get_nowait()
            queue.put_nowait(event)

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
            "gate_refusals": dict(self.gate.counters),
            "decision_to_intent_ms": {
                "count": int(latencies.size),
                "median": float(np.median(latencies)) if latencies.size else None,
                "p99": float(np.percentile(latencies, 99)) if latencies.size else None,
            },
        }
