"""The streaming decision maker: joint frames in, one at a time; behaviour decisions out.

Model (seed 3.5 and our additions, see ``docs/method-choices.md``):

1. Frames go into a ring buffer (O(1) per frame, no allocation).
2. Every ``hop`` seconds the last ``window`` seconds are classified: isolate the gesturing
   hand (:mod:`recogniser.isolation`), normalise it (:mod:`recogniser.normalise`), project
   and vote (:class:`recogniser.model.BehaviourModel`). The window's observation is a probability
   vector over the behaviours **plus** ``no_gesture``; it is all ``no_gesture`` when the arms
   are at rest, tracking is lost, the hand is outside the gesture space (not in front of
   the body, or both hands raised: mimes are one-handed), the hand moves faster than
   ``max_speed`` (mimes are slow), or the path is unlike its leading behaviour (its nearest
   library flight of that behaviour is more than ``novelty_factor`` typical distances away,
   per behaviour: ``novelty_factors``).
3. The last ``votes`` observations are combined with Hanning weights (seed figure 3.5): the
   middle of the recent past counts most, the oldest and newest least, so a single odd
   window neither starts nor ends a behaviour.
4. Hysteresis and dwell: a behaviour becomes current when its weighted probability is at
   least ``enter_threshold`` and it has led for ``dwell`` seconds (per behaviour:
   ``behaviour_dwell``; hover needs a longer hold); it stays current until its
   probability falls below ``exit_threshold``, then the state is ``no_gesture``.

The stream state lives here, outside the estimators (style rule 2).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from .isolation import REFERENCE_JOINTS, find_gesturing_part
from .model import BehaviourModel
from .normalise import body_yaw, normalise_path, rotate_about_vertical
from .pipeline import RecogniserConfig
from .resample import GapError, resample
from .types import NO_GESTURE, Decision, Reason, StreamStats
from .voting import HanningVote

# Joints the stream keeps; others in incoming frames are ignored.
_SHOULDERS = ("shoulder_left", "shoulder_right")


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
    """

    def __init__(
        self,
        model: BehaviourModel,
        config: RecogniserConfig,
        joint_names: Sequence[str],
        max_rate: float = 120.0,
    ):
        self.model = model
        self.config = config
        self.labels: tuple[str, ...] = (*model.classes, NO_GESTURE)
        wanted = (*config.candidates, *REFERENCE_JOINTS, *_SHOULDERS)
        self.joint_names = tuple(n for n in dict.fromkeys(wanted) if n in joint_names)
        self._take = np.array([list(joint_names).index(n) for n in self.joint_names], dtype=int)
        self._capacity = int(np.ceil(config.window * max_rate)) + 2
        # Doubled buffers: each frame is written twice, so the newest frames are always one
        # contiguous slice (no copy, no np.roll per window).
        self._times = np.full(2 * self._capacity, np.nan)
        self._positions = np.full((2 * self._capacity, len(self.joint_names), 3), np.nan)
        self._head = 0  # slot of the next frame
        self._count = 0
        self._last_time = -np.inf
        self._next_window = -np.inf
        self.vote = HanningVote(
            self.labels,
            NO_GESTURE,
            config.votes,
            config.enter_threshold,
            config.exit_threshold,
            config.dwell,
            dict(config.behaviour_dwell),
        )
        self._no_gesture = np.zeros(len(self.labels))
        self._no_gesture[-1] = 1.0
        self._shoulders = (
            (self.joint_names.index(_SHOULDERS[0]), self.joint_names.index(_SHOULDERS[1]))
            if all(s in self.joint_names for s in _SHOULDERS)
            else None
        )
        self._sample_dt = config.window / (config.length - 1)
        self._speed_lag = min(
            max(1, round(config.speed_baseline / self._sample_dt)), config.length - 1
        )
        factors = dict(config.novelty_factors)
        self._novelty_limit = model.typical_distance * np.array(
            [factors.get(c, config.novelty_factor) for c in model.classes], dtype=float
        )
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

    def _recent(self) -> tuple[np.ndarray, np.ndarray]:
        end = self._head + self._capacity
        return self._times[end - self._count : end], self._positions[end - self._count : end]

    def _observe(self, now: float) -> tuple[np.ndarray, str | None, Reason]:
        """The window's probability vector over ``labels``, its joint, and a no-gesture reason."""
        config = self.config
        times, positions = self._recent()
        first = np.searchsorted(times, now - config.window)
        times, positions = times[first:], positions[first:]
        if now - times[0] < config.min_coverage * config.window:
            return self._no_gesture, None, Reason.WARMING_UP
        yaw = 0.0
        if self._shoulders is not None:
            yaw = body_yaw(positions[:, self._shoulders[0]], positions[:, self._shoulders[1]])
        part, reason = find_gesturing_part(
            positions,
            self.joint_names,
            config.candidates,
            config.raise_height,
            config.min_raised_fraction,
            min_forward=config.min_forward,
            yaw=yaw,
            one_hand=config.one_hand,
            other_raised_fraction=config.other_raised_fraction,
            max_lateral=config.max_lateral,
        )
        if part is None:
            tracked = ~np.isnan(positions[..., 0]).any(axis=1)
            if tracked.mean() < config.min_coverage:
                reason = Reason.TRACKING_LOST
            return self._no_gesture, None, reason
        try:
            resampled = resample(
                times,
                rotate_about_vertical(part.path, yaw),
                config.length,
                now - config.window,
                now,
                max_gap=config.max_gap,
            )
        except GapError:
            return self._no_gesture, part.joint, Reason.TRACKING_LOST
        if self._speed_lag and config.max_speed < np.inf:
            step = resampled[self._speed_lag :] - resampled[: -self._speed_lag]
            speed = np.sqrt((step**2).sum(axis=1)).max() / (self._speed_lag * self._sample_dt)
            if speed > config.max_speed:
                return self._no_gesture, part.joint, Reason.TOO_FAST
        path = normalise_path(resampled, config.human_scale_floor, config.origin)
        scores = self.model.score(path[None])
        leader = int(np.argmax(scores.posterior[0]))
        if scores.nearest[0, leader] > self._novelty_limit[leader]:
            return self._no_gesture, part.joint, Reason.UNLIKE_ANY_BEHAVIOUR
        return np.append(scores.posterior[0], 0.0), part.joint, Reason.CLASSIFIED

    def _decide(self, now: float) -> Decision:
        observation, joint, reason = self._observe(now)
        self.stats.windows += 1
        if reason:
            self.stats.reasons[reason] = self.stats.reasons.get(reason, 0) + 1
        vote = self.vote.update(now, observation)
        self.stats.decisions_changed += int(vote.changed)
        return Decision(
            time=now,
            behaviour=vote.current,
            candidate=vote.leader,
            probabilities={
                label: float(p) for label, p in zip(self.labels, vote.weighted, strict=True)
            },
            window_start=now - self.config.window,
            window_end=now,
            changed=vote.changed,
            joint=joint,
            reason=reason,
        )


def run_stream(
    track, model: BehaviourModel, config: RecogniserConfig
) -> tuple[list[Decision], DecisionMaker]:
    """Feed a recorded track frame by frame through a fresh :class:`DecisionMaker`."""
    stream = DecisionMaker(model, config, track.joint_names)
    decisions = []
    for time, frame in zip(track.times, track.positions, strict=True):
        decision = stream.push(float(time), frame)
        if decision is not None:
            decisions.append(decision)
    return decisions, stream
