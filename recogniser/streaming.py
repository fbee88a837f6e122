"""The streaming decision maker: joint frames in, one at a time; behaviour decisions out.

Model (seed 3.5 and our additions, see ``docs/method-choices.md``):

1. Frames go into a ring buffer (O(1) per frame, no allocation) that holds the longest
   window.
2. Every ``hop`` seconds the windows that end now are classified and the most mime-like
   one kept, or none (:mod:`recogniser.observe`: body frame from whatever joints the data
   has, the active hand, two hypotheses through the thesis's classifier, the learnt
   rejection). The hop's observation is a probability vector over the behaviours **plus**
   ``no_gesture``.
3. The observations are combined with Hanning weights, with hysteresis and a dwell per
   behaviour (:class:`recogniser.voting.HanningVote`). This is the one confidence and dwell
   mechanism between a person and the drone: the service acts on the behaviours decided
   here and adds no threshold or hold of its own.
4. **A hold after a stroke is part of it**: people hold the hand still at the end of a
   stroke (the pull of a summon, the top of a take-off) before lowering it. Until the hand
   has left the gesture space (a window at rest, hand lost, or a gap) after a behaviour was
   decided, a behaviour whose flights are still (:mod:`recogniser.flight_shape`: hover)
   must lead ``hold_after_stroke`` seconds longer before it is decided: a summon's end hold
   must not become a hover that stops the summon, while a hand held on is one.
5. **Nothing is carried across a tracking gap**: a frame arriving more than ``max_gap``
   seconds after the previous one empties the buffer and resets the vote (its history and
   its dwell clock), so the stream decides again from frames after the gap only. A decision
   that was current before the gap ends there (the first decision after it says so).

The stream state lives here, outside the estimators (style rule 2).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .config import RecogniserConfig
from .flight_shape import FlightShape
from .model import BehaviourModel
from .observe import Observation, WindowObserver, stream_joints
from .rejection import MimeRejection
from .types import NO_GESTURE, Decision, Reason, StreamStats
from .voting import HanningVote

_DEFAULT = object()
_HAND_LEFT = frozenset(
    {Reason.ARMS_AT_REST, Reason.HAND_LOST, Reason.TRACKING_LOST, Reason.WARMING_UP}
)
"""Reasons that say the miming hand has left the gesture space (the stroke is over)."""


class DecisionMaker:
    """Sliding-window, Hanning-voted, hysteretic behaviour decisions for one person.

    Parameters
    ----------
    model : BehaviourModel
        Fitted on a behaviour library.
    config : RecogniserConfig
    joint_names : sequence of str
        The joints of every frame passed to :meth:`push`, in order.
    max_rate : float
        Highest frame rate expected (Hz); sizes the ring buffer.
    rejection : MimeRejection or None, optional
        The learnt rejection of non-mimes; default the model's own
        (:attr:`recogniser.model.BehaviourModel.rejection`); None keeps every classified
        window.
    """

    def __init__(
        self,
        model: BehaviourModel,
        config: RecogniserConfig,
        joint_names: Sequence[str],
        max_rate: float = 120.0,
        rejection: MimeRejection | object | None = _DEFAULT,
    ):
        self.model = model
        self.config = config
        self.labels: tuple[str, ...] = (*model.classes, NO_GESTURE)
        self.joint_names = tuple(n for n in stream_joints(config) if n in joint_names)
        self._take = np.array([list(joint_names).index(n) for n in self.joint_names], dtype=int)
        if rejection is _DEFAULT:
            rejection = model.rejection
        self.observer = WindowObserver(model, config, rejection, self.joint_names)  # type: ignore[arg-type]
        self._capacity = int(np.ceil(config.window * max_rate)) + 2
        # Doubled buffers: each frame is written twice, so the newest frames are always one
        # contiguous slice (no copy, no np.roll per window).
        self._times = np.full(2 * self._capacity, np.nan)
        self._positions = np.full((2 * self._capacity, len(self.joint_names), 3), np.nan)
        self._head = 0  # slot of the next frame
        self._count = 0
        self._last_time = -np.inf
        self._next_window = -np.inf
        self._ended_by_gap = False  # a behaviour was current when a gap reset the vote
        still = sorted(model.shaped(FlightShape.STILL))
        self.vote = HanningVote(
            self.labels,
            NO_GESTURE,
            config.votes,
            config.enter_threshold,
            config.exit_threshold,
            config.dwell,
            {
                **{model.classes[k]: config.still_dwell for k in still},
                **dict(config.behaviour_dwell),
            },
        )
        self._no_gesture = np.zeros(len(self.labels))
        self._no_gesture[-1] = 1.0
        self._hold_dwell = np.zeros(len(self.labels))
        self._hold_dwell[still] = config.hold_after_stroke
        self._after_stroke = False  # a behaviour was decided and the hand has not left since
        self.last_observation: Observation | None = None
        self.stats = StreamStats()

    @property
    def behaviour(self) -> str:
        return self.vote.current

    @property
    def last_time(self) -> float:
        """Time of the newest frame accepted (``-inf`` before the first)."""
        return self._last_time

    def push(self, time: float, positions: np.ndarray) -> Decision | None:
        """Add one frame ``(J, 3)`` (NaN = joint not tracked); return a Decision on window hops.

        Frames not newer than the last one (late, duplicated) are counted and dropped.
        """
        if not time > self._last_time:  # also catches NaN times
            self.stats.rejected_frames += 1
            return None
        if time - self._last_time > self.config.max_gap and self._count:
            self._forget()
        frame = np.asarray(positions, dtype=float)[self._take]
        frame[~np.isfinite(frame).all(axis=1)] = np.nan
        slot = self._head
        self._times[slot] = self._times[slot + self._capacity] = time
        self._positions[slot] = self._positions[slot + self._capacity] = frame
        self._head = (slot + 1) % self._capacity
        self._count = min(self._count + 1, self._capacity)
        self._last_time = time
        self.stats.frames += 1
        if time < self._next_window:
            return None
        self._next_window = time + self.config.hop - 1e-9
        return self._decide(time)

    def _forget(self) -> None:
        """A tracking gap: drop every frame and vote before it."""
        self._ended_by_gap = self.vote.current != NO_GESTURE
        self._after_stroke = False
        self._count = 0
        self._next_window = -np.inf
        self.vote.reset()
        self.observer.reset()
        self.stats.gaps += 1

    def _recent(self) -> tuple[np.ndarray, np.ndarray]:
        end = self._head + self._capacity
        return self._times[end - self._count : end], self._positions[end - self._count : end]

    def observe(self, now: float) -> Observation:
        """The hop's observation at ``now`` over the buffered frames (no vote); the observer
        takes its windows from them."""
        times, positions = self._recent()
        return self.observer.observe(times, positions, now)

    def _decide(self, now: float) -> Decision:
        observation = self.observe(now)
        self.last_observation = observation
        self.stats.windows += 1
        if observation.reason:
            self.stats.reasons[observation.reason] = (
                self.stats.reasons.get(observation.reason, 0) + 1
            )
        if observation.best is not None:
            vector = np.append(observation.best.posterior, 0.0)
            joint: str | None = observation.best.joint
        else:
            vector, joint = self._no_gesture, None
        if observation.reason in _HAND_LEFT:
            self._after_stroke = False
        vote = self.vote.update(now, vector, self._hold_dwell if self._after_stroke else None)
        if vote.changed and vote.current != NO_GESTURE:
            self._after_stroke = self._hold_dwell[self.labels.index(vote.current)] == 0
        changed = vote.changed or self._ended_by_gap
        self._ended_by_gap = False
        self.stats.decisions_changed += int(changed)
        return Decision(
            time=now,
            behaviour=vote.current,
            candidate=vote.leader,
            probabilities={
                label: float(p) for label, p in zip(self.labels, vote.weighted, strict=True)
            },
            window_start=now - observation.scale,
            window_end=now,
            changed=changed,
            joint=joint,
            reason=observation.reason,
        )


def run_stream(
    track, model: BehaviourModel, config: RecogniserConfig, **options
) -> tuple[list[Decision], DecisionMaker]:
    """Feed a recorded track frame by frame through a fresh :class:`DecisionMaker`."""
    stream = DecisionMaker(model, config, track.joint_names, **options)
    decisions = []
    for time, frame in zip(track.times, track.positions, strict=True):
        decision = stream.push(float(time), frame)
        if decision is not None:
            decisions.append(decision)
    return decisions, stream
