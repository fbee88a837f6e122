"""One hop of the stream: the windows that end now, classified, and the most mime-like kept.

Model (our design around the thesis's method; numbers in ``docs/method-choices.md``)
----------------------------------------------------------------------------------------
At every hop, for each window length ``W`` in ``RecogniserConfig.windows`` (0.6-2.2 s: a
short stroke is seen whole by a short window, a long one mostly by a long window):

1. **Body frame** (:mod:`recogniser.body_frame`): the reference (shoulder centre, else neck,
   else torso), decided from the window's data. None tracked in ``min_coverage`` of the
   frames of the *shortest* window: the person is not tracked now (``TRACKING_LOST``, the
   service's failsafe); in a longer window only: that window is skipped.
2. **Which hand** (``HAND_LOST``, ``ARMS_AT_REST``, ``BOTH_HANDS_RAISED``): a hand tracked
   in ``min_coverage`` of the frames and *active* (raised to ``active_elevation`` arm lengths
   from its shoulder) in ``active_fraction`` of them; one-handed: if the other hand is
   raised to ``other_elevation`` in ``other_raised_fraction`` of the frames, no gesture.
3. **Path**: the hand's body-frame path resampled evenly (every 0.05 s); faster than
   ``max_speed`` over 0.1 s is no mime (``TOO_FAST``: throws, swats).
4. **Three readings, one classifier**: the path as it is (resampled to ``length`` by time,
   normalised: start point removed, divided by its extent but not below the floor); the
   path levelled into the plane it moves in (:func:`recogniser.normalise.level_plane`) and
   cut to its newest ``planar_turns`` turns (:func:`~recogniser.normalise.newest_turns`),
   kept only if a *planar* behaviour leads it (a figure may be drawn in any plane, and
   again and again); the newest stroke of a to-and-fro motion
   (:func:`~recogniser.normalise.newest_stroke`), kept only if a *stroke* behaviour that may
   be repeated leads it (beckoning; a take-off may not: its backward stroke is a land).
   Which behaviours are planar, strokes or repeatable is learnt from their flights
   (:mod:`recogniser.flight_shape`), never listed by name. Each reading is projected on
   the library's temporal modes and voted by the bias-compensated k-NN
   (:class:`recogniser.model.BehaviourModel`).
5. **Learnt rejection** (:mod:`recogniser.rejection`): each candidate's probability of being
   a mime of its leader, from :mod:`recogniser.window_features`.

The hop's observation is the candidate with the highest probability, if it reaches
``rejection_threshold`` (``CLASSIFIED``); otherwise it is all no gesture (``NOT_A_MIME``, or
the furthest a window got: ``TOO_FAST``, ``BOTH_HANDS_RAISED``, ``ARMS_AT_REST``,
``HAND_LOST``, ``WARMING_UP``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from .body_frame import FALLBACKS, SHOULDERS, BodyFrame, Hand, Offsets, body_frame
from .config import RecogniserConfig
from .flight_shape import FlightShape
from .isolation import differential_entropy
from .model import BehaviourModel
from .normalise import level_plane, newest_stroke, newest_turns, normalise_path
from .rejection import MimeRejection
from .resample import GapError, resample
from .types import Reason
from .window_features import SAMPLE_DT, describe, pace

_FURTHEST = (
    Reason.NOT_A_MIME,
    Reason.TOO_FAST,
    Reason.BOTH_HANDS_RAISED,
    Reason.ARMS_AT_REST,
    Reason.HAND_LOST,
    Reason.TRACKING_LOST,
    Reason.WARMING_UP,
)
"""No-gesture reasons, the furthest a window got first."""


class Hypothesis(IntEnum):
    """How a window's path was read: as it is, levelled into its plane and cut to its newest
    turn (for planar behaviours), or as the newest stroke of a to-and-fro motion (for
    stroke behaviours)."""

    AS_IS = 0
    LEVELLED = 1
    STROKE = 2


@dataclass(frozen=True)
class Candidate:
    """One classified window: its length, hypothesis, hand, leader, posterior, features, the
    learnt probability that it is a mime of its leader, and its distance from the leader's
    nearest library flight (in typical library neighbour distances)."""

    scale: float
    hypothesis: Hypothesis
    joint: str
    leader: int
    posterior: np.ndarray
    features: np.ndarray
    mime: float
    novelty: float = 0.0
    reading: np.ndarray | None = None
    """The normalised path ``(length, 3)`` that was classified, if the observer keeps them
    (:attr:`WindowObserver.keep_readings`: enrolment does; recordings do not)."""


@dataclass(frozen=True)
class Observation:
    """A hop's outcome: the kept candidate (``best``, None if none passed), every candidate,
    the reason, and the span the observation covers."""

    reason: Reason
    best: Candidate | None
    candidates: tuple[Candidate, ...]
    scale: float


def stream_joints(config: RecogniserConfig) -> tuple[str, ...]:
    """The joints the stream reads: candidates, their elbows, shoulders, fallbacks, head."""
    elbows = tuple(f"elbow_{c.rsplit('_', 1)[-1]}" for c in config.candidates)
    return tuple(dict.fromkeys((*config.candidates, *elbows, *SHOULDERS, *FALLBACKS, "head")))


class WindowObserver:
    """Classify the windows that end at a hop (module docstring), for one person's stream.

    Parameters
    ----------
    model : BehaviourModel
    config : RecogniserConfig
    rejection : MimeRejection or None
        The learnt rejection; None keeps every classified window (probability 1), as when
        collecting the windows the rejection is fitted on.
    joint_names : sequence of str
        The joints of the positions passed to :meth:`observe`.
    """

    def __init__(
        self,
        model: BehaviourModel,
        config: RecogniserConfig,
        rejection: MimeRejection | None,
        joint_names: Sequence[str],
    ):
        self.model, self.config, self.rejection = model, config, rejection
        self.joint_names = tuple(joint_names)
        self.keep_readings = False
        self.offsets = Offsets()
        self._planar = model.shaped(FlightShape.PLANAR)
        self._strokes = frozenset(
            k for k in model.shaped(FlightShape.STROKE) if model.classes[k] in model.repeatable
        )
        self._scales = tuple(sorted(config.windows))

    @property
    def threshold(self) -> float:
        """The rejection threshold in force: the config's, else the rejection's own (0
        without a rejection: every window's probability is then 1)."""
        if self.config.rejection_threshold is not None:
            return self.config.rejection_threshold
        return self.rejection.threshold if self.rejection is not None else 0.0

    def reset(self) -> None:
        """Forget this person's measured body offsets (after a tracking gap)."""
        self.offsets.reset()

    def observe(self, times: np.ndarray, positions: np.ndarray, now: float) -> Observation:
        """The hop at ``now`` over the recent frames ``times (T,)``, ``positions (T, J, 3)``."""
        candidates: list[Candidate] = []
        reasons: list[Reason] = []
        c = self.config
        start = int(np.searchsorted(times, now - self._scales[-1]))
        times = times[start:]
        whole = (
            body_frame(
                positions[start:], self.joint_names, c.candidates, c.min_coverage, self.offsets
            )
            if len(times)
            else None
        )
        for k, scale in enumerate(self._scales):
            first = int(np.searchsorted(times, now - scale))
            t = times[first:]
            if whole is None or len(t) < 2 or now - t[0] < c.min_coverage * scale:
                reasons.append(Reason.WARMING_UP)
                continue
            body = whole.since(first)
            if whole.reference is None or body.coverage < c.min_coverage:
                if k == 0:  # nobody tracked now: the failsafe's business, classify nothing
                    return Observation(Reason.TRACKING_LOST, None, (), scale)
                reasons.append(Reason.TRACKING_LOST)
                continue
            reason = self._classify(t, body, now, scale, candidates)
            reasons.append(reason)
        return select(candidates, reasons, self.threshold, self._scales[-1])

    def _hand(self, body: BodyFrame) -> tuple[Hand | None, Reason]:
        c = self.config
        tracked = {n: h for n, h in body.hands.items() if h.tracked.mean() >= c.min_coverage}
        if not tracked:
            return None, Reason.HAND_LOST
        active = [
            h
            for h in tracked.values()
            if np.mean(h.tracked & (h.elevation >= c.active_elevation)) >= c.active_fraction
        ]
        if not active:
            return None, Reason.ARMS_AT_REST
        if c.one_hand:
            # A hand on the hip is active (it is not hanging) but not raised: only a second
            # hand raised to about the torso breaks the one-hand rule.
            raised = [
                h
                for h in body.hands.values()
                if np.mean(h.tracked & (h.elevation >= c.other_elevation))
                >= c.other_raised_fraction
            ]
            if len(raised) > 1:
                return None, Reason.BOTH_HANDS_RAISED
            if raised:
                hand = raised[0]
                if all(h.joint != hand.joint for h in active):
                    return None, Reason.ARMS_AT_REST  # the raised hand is not up long enough
                return hand, Reason.CLASSIFIED
        # The most informative active hand (seed 3.2).
        return max(active, key=lambda h: differential_entropy(h.path)), Reason.CLASSIFIED

    def _classify(
        self, t: np.ndarray, body: BodyFrame, now: float, scale: float, out: list[Candidate]
    ) -> Reason:
        c, model = self.config, self.model
        hand, reason = self._hand(body)
        if hand is None:
            return reason
        n = max(round(scale / SAMPLE_DT) + 1, 4)
        try:
            path = resample(t, hand.path, n, now - scale, now, max_gap=c.max_gap)
        except GapError:
            return Reason.HAND_LOST
        motion = pace(path, scale / (n - 1))
        if motion.peak_speed > c.max_speed:
            return Reason.TOO_FAST
        others = [h for name, h in body.hands.items() if name != hand.joint]
        other = others[0].elevation if others else np.full(len(t), np.nan)
        head = np.linalg.norm(hand.path - body.head, axis=1) / body.arm
        level, spread = level_plane(path)
        cut, turns = newest_turns(level, c.planar_turns)
        stroke, reversals = newest_stroke(path, scale / (n - 1))
        # (reading, path, the leaders it is kept for: None = any)
        hypotheses: list[tuple[Hypothesis, np.ndarray, frozenset[int] | None]] = [
            (Hypothesis.AS_IS, _evenly(path, c.length), None)
        ]
        if c.level_planar and self._planar:
            hypotheses.append((Hypothesis.LEVELLED, _evenly(cut, c.length), self._planar))
        if c.newest_stroke and reversals >= 2 and self._strokes:
            hypotheses.append((Hypothesis.STROKE, _evenly(stroke, c.length), self._strokes))
        for hypothesis, resampled, only in hypotheses:
            normalised = normalise_path(resampled, c.human_scale_floor, c.origin)
            scores = model.score(normalised[None])
            posterior = scores.posterior[0]
            leader = int(np.argmax(posterior))
            if only is not None and leader not in only:
                continue
            novelty = scores.nearest[0] / model.typical_distance
            features = describe(
                path=path,
                arm=body.arm,
                scale=scale,
                hypothesis=hypothesis,
                posterior=posterior,
                novelty=novelty,
                leader=leader,
                elevation=np.where(hand.tracked, hand.elevation, np.nan),
                reach=np.where(hand.tracked, hand.reach, np.nan),
                outward=np.where(hand.tracked, hand.outward, np.nan),
                other_elevation=other,
                head_distance=head,
                turns=turns,
                spread=spread,
                motion=motion,
            )
            mime = 1.0
            if self.rejection is not None:
                mime = self.rejection.probability(features, model.classes[leader])
            out.append(
                Candidate(
                    scale,
                    hypothesis,
                    hand.joint,
                    leader,
                    posterior,
                    features,
                    mime,
                    float(novelty[leader]),
                    normalised if self.keep_readings else None,
                )
            )
        return Reason.NOT_A_MIME


def select(
    candidates: Sequence[Candidate], reasons: Sequence[Reason], threshold: float, scale: float
) -> Observation:
    """The hop's observation from its candidates: the most mime-like one (of equals, the one
    nearest its leader's library flights) if its probability reaches ``threshold``; else no
    gesture, for the furthest of the windows' ``reasons``.
    ``scale`` is the span reported when no candidate was kept."""
    if not candidates:
        reason = min(reasons, key=_FURTHEST.index) if reasons else Reason.WARMING_UP
        return Observation(reason, None, (), scale)
    best = max(candidates, key=lambda c: (c.mime, -c.novelty))  # a tie: the closest fit
    if best.mime < threshold:
        return Observation(Reason.NOT_A_MIME, None, tuple(candidates), best.scale)
    return Observation(Reason.CLASSIFIED, best, tuple(candidates), best.scale)


def _evenly(path: np.ndarray, length: int) -> np.ndarray:
    """An evenly sampled path ``(n, 3)`` resampled to ``length`` samples."""
    old = np.linspace(0.0, 1.0, len(path))
    new = np.linspace(0.0, 1.0, length)
    return np.column_stack([np.interp(new, old, path[:, k]) for k in range(path.shape[1])])
