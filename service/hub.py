"""Per-user recognition: one :class:`~recogniser.streaming.DecisionMaker` per tracked user.

The hub is what the Zenoh subscriber feeds. It never raises on bad input: malformed payloads
are counted as dropped (with the last reason kept for the health endpoint), late and
duplicated frames as rejected by the user's stream. It is thread-safe because Zenoh calls
back on its own threads.

A tracker that knows where the person stands sends ``user_ned`` with its frames; the hub
keeps the newest and offers it (:meth:`StreamHub.user_position`) while it is no older than
:data:`USER_POSITION_MAX_AGE_S` on the tracker's clock, so a summon never flies towards
where somebody stood a while ago.
"""

from __future__ import annotations

import threading
import time as wallclock
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

from contract.keys import check_user
from contract.payload import PayloadError, decode_frame
from recogniser.joints import JOINTS
from recogniser.model import BehaviourModel
from recogniser.pipeline import RecogniserConfig
from recogniser.streaming import DecisionMaker
from recogniser.types import Decision

USER_POSITION_MAX_AGE_S = 1.0  # tracker seconds a reported user position stays current


@dataclass
class UserState:
    stream: DecisionMaker
    last_decision: Decision | None = None
    last_frame_wall: float = 0.0  # wall-clock time the last frame arrived (for stall detection)
    history: deque = field(default_factory=lambda: deque(maxlen=200))
    user_ned: tuple[float, float, float] | None = None  # newest position the tracker reported
    user_ned_time: float = -float("inf")  # tracker clock


@dataclass
class HubMetrics:
    """Counters of everything that came in; drops by kind: ``"key"`` (not a user's joint
    key), ``"payload"`` (malformed), ``"capacity"`` (more users than allowed)."""

    frames_in: int = 0
    frames_dropped: int = 0
    dropped_by_kind: dict[str, int] = field(default_factory=dict)
    decisions: int = 0
    last_error: str = ""


class StreamHub:
    """Route joint frames to per-user decision makers and keep their current decisions.

    Parameters
    ----------
    model : BehaviourModel
    config : RecogniserConfig
    max_users : int
        Users beyond this many are refused (counted ``"capacity"``).
    streams : callable, optional
        Makes a new user's :class:`DecisionMaker` (default: ``DecisionMaker(model, config,
        JOINTS)`` with the shipped rejection); the evaluation passes its own to replay
        recorded windows through this same path.
    """

    def __init__(
        self,
        model: BehaviourModel,
        config: RecogniserConfig,
        max_users: int = 64,
        streams: Callable[[], DecisionMaker] | None = None,
    ):
        self.model = model
        self.config = config
        self.max_users = max_users
        self._streams = streams or (lambda: DecisionMaker(model, config, JOINTS))
        self.metrics = HubMetrics()
        self._users: dict[str, UserState] = {}
        self._lock = threading.Lock()

    def ingest(self, user: str, payload: bytes | str) -> Decision | None:
        """Decode and stream one frame; return the decision if a window was classified."""
        with self._lock:
            self.metrics.frames_in += 1
            try:
                check_user(user)
            except ValueError as error:
                self._drop("key", str(error))
                return None
            try:
                frame = decode_frame(payload)
            except PayloadError as error:
                self._drop("payload", f"{user}: {error}")
                return None
            state = self._users.get(user)
            if state is None:
                if len(self._users) >= self.max_users:
                    self._drop("capacity", f"{user}: more than {self.max_users} users")
                    return None
                state = UserState(self._streams())
                self._users[user] = state
            state.last_frame_wall = wallclock.monotonic()
            if frame.user_ned is not None and frame.time >= state.user_ned_time:
                state.user_ned, state.user_ned_time = frame.user_ned, frame.time
            decision = state.stream.push(frame.time, frame.positions)
            if decision is not None:
                state.last_decision = decision
                state.history.append(decision)
                self.metrics.decisions += 1
            return decision

    def reject_key(self, key: str) -> None:
        """Count a sample on a key that names no user (``pantomime/<bad>/joints``)."""
        with self._lock:
            self.metrics.frames_in += 1
            self._drop("key", f"{key!r} is not pantomime/<user>/joints")

    def _drop(self, kind: str, why: str) -> None:
        self.metrics.frames_dropped += 1
        self.metrics.dropped_by_kind[kind] = self.metrics.dropped_by_kind.get(kind, 0) + 1
        self.metrics.last_error = why

    def users(self) -> list[str]:
        with self._lock:
            return sorted(self._users)

    def current(self, user: str) -> Decision | None:
        with self._lock:
            state = self._users.get(user)
            return state.last_decision if state else None

    def history(self, user: str) -> list[Decision]:
        with self._lock:
            state = self._users.get(user)
            return list(state.history) if state else []

    def user_position(self, user: str) -> tuple[float, float, float] | None:
        """Where the tracker last said ``user`` stands (NED from home), or None if it never
        did or that was more than :data:`USER_POSITION_MAX_AGE_S` before their newest frame."""
        with self._lock:
            state = self._users.get(user)
            if state is None or state.user_ned is None:
                return None
            age = state.stream.last_time - state.user_ned_time
            return state.user_ned if age <= USER_POSITION_MAX_AGE_S else None

    def seconds_since_frame(self, user: str) -> float:
        """Wall seconds since the user's last frame (inf if never seen): stalled streams."""
        with self._lock:
            state = self._users.get(user)
            return wallclock.monotonic() - state.last_frame_wall if state else float("inf")

    def rejected_frames(self) -> int:
        with self._lock:
            return sum(s.stream.stats.rejected_frames for s in self._users.values())
