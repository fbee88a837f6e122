"""Per-user recognition: one :class:`~recogniser.streaming.DecisionMaker` per tracked user.

The hub is what the Zenoh subscriber feeds. It never raises on bad input: every frame that
comes in is counted once, as accepted, dropped (malformed, oversized, a bad key, no room)
or rejected (a frame the user's stream cannot take), so ``frames_in == frames_accepted +
frames_dropped + frames_rejected`` always. It is thread-safe because Zenoh calls back on
its own threads.

**The stream's clock** is the tracker's, judged against the receive clock. A frame is
**accepted** if it is newer than the user's last accepted frame and at most ``max_lead_s``
(1.5 s) ahead of where that clock should be now: the last accepted time plus the wall
seconds since it arrived. So no single frame moves the clock by more than that. A frame
further ahead, or more than ``max_lead_s`` behind (a tracker restarted, a clock stepped
back), is rejected (``"ahead"`` / ``"late"``) but remembered as the start of a possible new
clock; :data:`CONFIRM_FRAMES` such frames in a row, each consistent with the one before and
none of the current clock's in between, are a real jump: the stream starts again on the new
clock (its recogniser too: nothing is carried across). A few outliers never move the clock,
and a stream that restarts on a new clock is taken back within three frames (it used to be
locked out until the user was forgotten, 10 s). Measured by ``tests/service/test_hub.py``:
one frame at ``t = -1e12`` on a fresh stream, then one every 5 s, used to lock the pilot out
for good (882 of 882 frames "ahead"); 12 frames at the clock + 4.9 s over 6 s used to ratchet
it 58 s ahead (175 of 175 real frames "late"). One session able to put on a user's key can
still interleave frames a little ahead of the clock; that is why only the user's own
tracker may put there (:class:`contract.session.AccessPolicy`). Liveness
(:meth:`StreamHub.seconds_since_frame`) is refreshed by accepted frames only.

**Admission.** A user whose stream has accepted nothing for ``user_timeout_s`` (wall clock)
is forgotten: when room is needed, when a frame for it arrives, and at each
:meth:`StreamHub.evict_idle`. Each user belongs to a tracker (``owner``: the access policy
says which tracker may publish which users; without one, everyone is in one pool), and one
tracker holds at most ``max_users_per_tracker`` users: a tracker that floods new user keys
only displaces its own. A new user displaces a weak one (one accepting fewer than
:data:`LIVE_RATE` frames a second, the users never in control first, the slowest then the
longest silent), never the user in control, and never a live stream: 1,000 keys at 300 puts
a second used to keep 16 slots full and a pilot who started after them out for good.
``on_forget`` is told every user forgotten, so that each per-user map elsewhere (the
console's, the safety gate's) forgets it too.

Locks: decoding happens before any lock is taken; the table lock guards only the dict of
users and the counters; each user's stream has its own lock, so classifying one user's
window never blocks a reader (REST, the queryable) or another user's frames.

A tracker that knows where the person stands sends ``user_ned`` with its frames; the hub
keeps the newest and offers it (:meth:`StreamHub.user_position`) while it is no older than
:data:`USER_POSITION_MAX_AGE_S` on the tracker's clock, so a summon never flies towards
where somebody stood a while ago.
"""

from __future__ import annotations

import threading
import time as wallclock
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

from contract.keys import check_user
from contract.payload import MAX_FRAME_BYTES, JointFrame, PayloadError, decode_frame
from recogniser.joints import JOINTS
from recogniser.model import BehaviourModel
from recogniser.pipeline import RecogniserConfig
from recogniser.streaming import DecisionMaker
from recogniser.types import Decision

USER_POSITION_MAX_AGE_S = 1.0  # tracker seconds a reported user position stays current
MAX_LEAD_S = 1.5
"""How far (tracker seconds) one frame may move its stream's clock beyond the wall seconds
since the last: a replay's 1 s gaps between recordings (``pantomime publish --speed 0``) and
any pause (the clock advances with the wall) stay inside."""
CONFIRM_FRAMES = 3
"""Consecutive frames on a new clock (far ahead or behind the stream's) that make it the
stream's clock."""
LIVE_RATE = 5.0
"""Accepted frames a second (over the stream's life, its first second counting as one)
that make a stream live: a new user never displaces it."""
USER_TIMEOUT_S = 10.0
"""Wall seconds without an accepted frame after which a user is forgotten."""


@dataclass
class _NewClock:
    """Frames that may be a new clock for a stream: how many, the newest's times."""

    count: int
    last_time: float  # tracker clock
    last_wall: float


@dataclass
class UserState:
    stream: DecisionMaker
    last_accepted_wall: float  # when the last accepted frame arrived (stall detection)
    owner: str = ""  # the tracker (or pool of trackers) that may publish this user
    admitted_wall: float = 0.0
    accepted: int = 0
    was_controller: bool = False
    new_clock: _NewClock | None = None
    last_time: float = -float("inf")  # tracker time of the last accepted frame
    last_decision: Decision | None = None
    history: deque = field(default_factory=lambda: deque(maxlen=200))
    user_ned: tuple[float, float, float] | None = None  # newest position the tracker reported
    user_ned_time: float = -float("inf")  # tracker clock
    lock: threading.Lock = field(default_factory=threading.Lock)
    evicted: bool = False


@dataclass
class HubMetrics:
    """Counters of everything that came in.

    Drops by kind: ``"key"`` (not a user's joint key), ``"oversize"`` (over
    :data:`~contract.payload.MAX_FRAME_BYTES`, never decoded), ``"payload"`` (malformed),
    ``"capacity"`` (more users than allowed). Rejections by reason: ``"late"`` (not newer
    than the stream's last frame), ``"ahead"`` (more than ``max_lead_s`` ahead of its clock).
    ``last_error`` is one short line (it never quotes more than a few characters of a payload).
    """

    frames_in: int = 0
    frames_accepted: int = 0
    frames_dropped: int = 0
    frames_rejected: int = 0
    dropped_by_kind: dict[str, int] = field(default_factory=dict)
    rejected_by_reason: dict[str, int] = field(default_factory=dict)
    decisions: int = 0
    users_evicted: int = 0
    last_error: str = ""


class StreamHub:
    """Route joint frames to per-user decision makers and keep their current decisions.

    Parameters
    ----------
    model, config
        The fitted behaviour model and the recogniser's configuration.
    max_users : int
        Users tracked at once; a new user beyond it is dropped (``"capacity"``) unless an
        idle or weak one can be forgotten (module docstring).
    max_users_per_tracker : int, optional
        Users one tracker (``owner``) may hold at once (default ``max_users``).
    owner : callable, optional
        The tracker that may publish a user (:meth:`contract.session.AccessPolicy.owner`);
        default: one pool for everyone.
    on_forget : callable, optional
        Called with each user forgotten (outside the hub's locks, on the caller's thread).
    controller : callable, optional
        Who is in control now (the safety gate's controller): never displaced, and marked
        as having been in control.
    max_lead_s : float
        How far ahead of its stream's clock a frame may be (see the module docstring).
    user_timeout_s : float
        Wall seconds without an accepted frame after which a user is forgotten.
    clock : callable
        The wall clock (monotonic seconds); tests pass their own.
    streams : callable, optional
        Makes a new user's :class:`DecisionMaker` (default: ``DecisionMaker(model, config,
        JOINTS)`` with the model's rejection); the evaluation passes its own to replay
        recorded windows through this same path.
    enrolled : mapping of str to BehaviourModel, optional
        Per user who enrolled (:mod:`recogniser.enrolment`), the model with their own
        examples; their streams use it.
    """

    def __init__(
        self,
        model: BehaviourModel,
        config: RecogniserConfig,
        max_users: int = 64,
        max_lead_s: float = MAX_LEAD_S,
        user_timeout_s: float = USER_TIMEOUT_S,
        clock: Callable[[], float] = wallclock.monotonic,
        streams: Callable[[], DecisionMaker] | None = None,
        max_users_per_tracker: int | None = None,
        owner: Callable[[str], str] | None = None,
        on_forget: Callable[[str], None] | None = None,
        controller: Callable[[], str | None] | None = None,
        enrolled: Mapping[str, BehaviourModel] | None = None,
    ):
        quota = max_users if max_users_per_tracker is None else max_users_per_tracker
        if max_users < 1 or quota < 1 or not max_lead_s > 0 or not user_timeout_s > 0:
            raise ValueError("max_users, max_lead_s and user_timeout_s must be positive")
        self.model = model
        self.config = config
        self.max_users = max_users
        self.max_users_per_tracker = min(quota, max_users)
        self.owner = owner or (lambda user: "")
        self.on_forget = on_forget
        self.controller = controller or (lambda: None)
        self.max_lead_s = max_lead_s
        self.user_timeout_s = user_timeout_s
        self.clock = clock
        self._streams = streams or (lambda: DecisionMaker(model, config, JOINTS))
        self._enrolled = dict(enrolled or {})
        self.metrics = HubMetrics()
        self._users: dict[str, UserState] = {}
        self._lock = threading.Lock()
        self._forgotten: list[str] = []  # told to on_forget once the table lock is let go

    # -- frames in ---------------------------------------------------------------------------

    def ingest(self, user: str, payload: bytes | str) -> Decision | None:
        """Decode and stream one frame; return the decision if a window was classified."""
        try:
            check_user(user)
        except ValueError as error:
            self._count_drop("key", str(error))
            return None
        try:
            frame = decode_frame(payload)  # no lock held: parsing never blocks anyone else
        except PayloadError as error:
            self._count_drop("payload", f"{user}: {error}")
            return None
        except Exception as error:  # a decoder bug must not escape into Zenoh's thread
            self._count_drop("payload", f"{user}: {type(error).__name__} while decoding")
            return None
        return self.ingest_frame(user, frame)

    def ingest_frame(self, user: str, frame: JointFrame) -> Decision | None:
        """Stream one decoded frame of a valid ``user`` (see :meth:`ingest`)."""
        now = self.clock()
        owner = self.owner(user)
        with self._lock:
            state = self._state_for(user, owner, now)
            if state is None:
                self._drop("capacity", f"{user}: no room ({self.max_users} users, "
                           f"{self.max_users_per_tracker} a tracker)")  # fmt: skip
        self._tell_forgotten()
        if state is None:
            return None
        with state.lock:
            reason = self._rejection(state, frame.time, now)
            if reason == "new clock":  # a real jump: the stream starts again on it
                state.stream = self._streams()
            elif reason:
                self._count_reject(reason)
                return None
            state.new_clock = None
            state.accepted += 1
            state.was_controller = state.was_controller or user == self.controller()
            state.last_time, state.last_accepted_wall = frame.time, now
            if frame.user_ned is not None:
                state.user_ned, state.user_ned_time = frame.user_ned, frame.time
            decision = state.stream.push(frame.time, frame.positions)
            if decision is not None:
                state.last_decision = decision
                state.history.append(decision)
        with self._lock:
            self.metrics.frames_in += 1
            self.metrics.frames_accepted += 1
            self.metrics.decisions += decision is not None
        return decision

    def reject_key(self, key: str) -> None:
        """Count a sample on a key that names no user (``pantomime/<bad>/joints``)."""
        self._count_drop("key", f"{key[:100]!r} is not pantomime/<user>/joints")

    def reject_oversized(self, key: str, size: int) -> None:
        """Count a payload refused for its size before it was read (:data:`MAX_FRAME_BYTES`)."""
        self._count_drop(
            "oversize", f"{key[:100]}: {size}-byte payload over the {MAX_FRAME_BYTES}-byte limit"
        )

    def _state_for(self, user: str, owner: str, now: float) -> UserState | None:
        """The user's state (lock held), a fresh one for a new or long-silent user, or None
        if there is no room (module docstring, *Admission*)."""
        state = self._users.get(user)
        if state is not None and not self._idle(state, now):
            return state
        if state is not None:  # silent for user_timeout_s: its tracker starts again
            self._forget(user)
        mine = [s for s in self._users.values() if s.owner == owner]
        full = len(self._users) >= self.max_users
        if full or len(mine) >= self.max_users_per_tracker:
            for name in [n for n, s in self._users.items() if self._idle(s, now)]:
                self._forget(name)
            mine = [s for s in self._users.values() if s.owner == owner]
            if len(mine) >= self.max_users_per_tracker:
                victim = self._weakest(mine, now)  # a tracker displaces only its own
            elif len(self._users) >= self.max_users:
                victim = self._weakest(list(self._users.values()), now)
            else:
                victim = None
            if victim is None and (
                len(mine) >= self.max_users_per_tracker or len(self._users) >= self.max_users
            ):
                return None
            if victim is not None:
                self._forget(next(n for n, s in self._users.items() if s is victim))
        if user in self._enrolled:  # the library with this user's own examples
            stream = DecisionMaker(self._enrolled[user], self.config, JOINTS)
        else:
            stream = self._streams()
        state = UserState(stream, now, owner, now)
        self._users[user] = state
        return state

    def _weakest(self, candidates: list[UserState], now: float) -> UserState | None:
        """The user a newcomer may displace: not in control, not live; the users never in
        control first, then the slowest, then the longest silent. None if nobody may go."""
        weak = [
            s
            for s in candidates
            if s is not self._users.get(self.controller() or "")
            and s.accepted / max(now - s.admitted_wall, 1.0) < LIVE_RATE
        ]
        if not weak:
            return None
        return min(
            weak,
            key=lambda s: (
                s.was_controller,
                s.accepted / max(now - s.admitted_wall, 1.0),
                s.last_accepted_wall,
            ),
        )

    def _rejection(self, state: UserState, t: float, now: float) -> str:
        """Why the stream cannot take a frame at tracker time ``t`` (``""``: it can;
        ``"new clock"``: it can, as the start of a new clock). Module docstring."""
        if state.last_time == -float("inf"):
            return ""  # the first frame sets the clock
        expected = state.last_time + (now - state.last_accepted_wall)
        if state.last_time < t <= expected + self.max_lead_s:
            return ""
        if state.last_time - self.max_lead_s <= t <= state.last_time:
            return "late"  # a duplicate, or a frame overtaken by a newer one
        new = state.new_clock  # far ahead or far behind: a new clock, or an outlier?
        if new is not None:
            new_expected = new.last_time + (now - new.last_wall)
            if new.last_time < t <= new_expected + self.max_lead_s:
                new.count += 1
                new.last_time, new.last_wall = t, now
                if new.count >= CONFIRM_FRAMES:
                    return "new clock"
                return "ahead" if t > expected else "late"
        state.new_clock = _NewClock(1, t, now)
        return "ahead" if t > expected else "late"

    def _idle(self, state: UserState, now: float) -> bool:
        return now - state.last_accepted_wall > self.user_timeout_s

    def _forget(self, user: str) -> None:
        """Forget ``user`` (table lock held); ``on_forget`` hears of it after the lock."""
        self._users.pop(user).evicted = True
        self.metrics.users_evicted += 1
        self._forgotten.append(user)

    def _tell_forgotten(self) -> None:
        with self._lock:
            forgotten, self._forgotten = self._forgotten, []
        if self.on_forget is not None:
            for user in forgotten:
                self.on_forget(user)

    def evict_idle(self) -> list[str]:
        """Forget every user silent for ``user_timeout_s``; return their names."""
        now = self.clock()
        with self._lock:
            idle = sorted(name for name, state in self._users.items() if self._idle(state, now))
            for name in idle:
                self._forget(name)
        self._tell_forgotten()
        return idle

    def _count_drop(self, kind: str, why: str) -> None:
        with self._lock:
            self._drop(kind, why)

    def _drop(self, kind: str, why: str) -> None:
        self.metrics.frames_in += 1
        self.metrics.frames_dropped += 1
        self.metrics.dropped_by_kind[kind] = self.metrics.dropped_by_kind.get(kind, 0) + 1
        self.metrics.last_error = why[:300]

    def _count_reject(self, reason: str) -> None:
        with self._lock:
            self.metrics.frames_in += 1
            self.metrics.frames_rejected += 1
            rejected = self.metrics.rejected_by_reason
            rejected[reason] = rejected.get(reason, 0) + 1

    # -- reading -----------------------------------------------------------------------------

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
            age = state.last_time - state.user_ned_time
            return state.user_ned if age <= USER_POSITION_MAX_AGE_S else None

    def seconds_since_frame(self, user: str) -> float:
        """Wall seconds since the user's last *accepted* frame (inf if unknown): a stream that
        only sends frames it cannot use is as stalled as one that sends nothing."""
        now = self.clock()
        with self._lock:
            state = self._users.get(user)
            return now - state.last_accepted_wall if state else float("inf")

    def rejected_frames(self) -> int:
        with self._lock:
            return self.metrics.frames_rejected
