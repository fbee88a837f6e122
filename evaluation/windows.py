"""Every window the stream classified, recorded once, labelled from the ground truth, and
replayed through the same stream and gate with any rejection model and threshold.

Classifying a window (body frame, resampling, two hypotheses through the k-NN, features) is
what costs; the learnt rejection and its threshold only pick among the candidates a hop
already has. So the evaluation records each hop's candidates once
(:func:`record`, through the service's own path with no rejection), fits the rejection on
them (:mod:`evaluation.fit_rejection`), and sweeps the threshold by replaying the recorded
hops through the real :class:`~recogniser.streaming.DecisionMaker`, hub and gate
(:func:`replay_producer`): the same frames arrive, the same vote and gate run, only the
observer answers from the record. A test checks that a replay gives the very decisions the
live stream gives.

Labels of a candidate (window ``[now - W, now]`` led by behaviour ``c``):

* in the stroke of a mime of behaviour ``b``: the window overlaps the stroke by at least half
  of the shorter of the two and ends no later than 0.5 s after the stroke; it is a mime
  (1) if ``c == b``, else not (0: a mime of another behaviour, led wrongly);
* elsewhere inside a mime's episode (preparation, holds, retraction) or within 0.5 s of it:
  not used (neither a mime of its leader nor everyday motion);
* anywhere else: everyday motion, not a mime (0).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace

import numpy as np

from recogniser.config import RecogniserConfig
from recogniser.joints import JOINTS
from recogniser.model import BehaviourModel
from recogniser.observe import Candidate, Observation, WindowObserver, select
from recogniser.rejection import MimeRejection
from recogniser.streaming import DecisionMaker
from recogniser.types import Reason

from .cases import Case
from .service_path import ServiceRun, payloads, run_service

STROKE_OVERLAP = 0.5
AFTER_STROKE = 0.5


@dataclass
class Hop:
    """One recorded hop: its time, and its candidates or (if none) why not; ``scored``: the
    candidates with a rejection model's probabilities (:func:`score`)."""

    time: float
    reason: Reason
    candidates: tuple[Candidate, ...]
    scored: tuple[Candidate, ...] = ()


def score(hops: Iterable[Hop], model: BehaviourModel, rejection: MimeRejection | None) -> None:
    """Set every hop's ``scored`` candidates: probabilities from ``rejection`` (1 if None),
    computed in one batch per leading behaviour."""
    hops = list(hops)
    found = [(h, k, c) for h in hops for k, c in enumerate(h.candidates)]
    mime = np.ones(len(found))
    if rejection is not None and found:
        leaders = np.array([c.leader for _, _, c in found])
        features = np.array([c.features for _, _, c in found])
        for code in np.unique(leaders):
            rows = leaders == code
            mime[rows] = rejection.probabilities(features[rows], model.classes[code])
    scored: dict[int, list[Candidate]] = {}
    for (hop, _, candidate), p in zip(found, mime, strict=True):
        scored.setdefault(id(hop), []).append(replace(candidate, mime=float(p)))
    for hop in hops:
        hop.scored = tuple(scored.get(id(hop), ()))


@dataclass
class Recording:
    """The recorded hops of one case, and the candidates' labels."""

    case: Case
    hops: list[Hop]
    labels: list[np.ndarray] = field(default_factory=list)
    """Per hop, per candidate: 1 mime of its leader, 0 not, -1 unused."""
    encoded: list[bytes] | None = None
    """The frames as sent, kept between replays (not pickled)."""
    scored_by: object = None
    """The rejection model the hops' ``scored`` candidates were scored with."""

    def __getstate__(self) -> dict:
        return {**self.__dict__, "encoded": None, "scored_by": None}

    def rescore(self, model: BehaviourModel, rejection: MimeRejection | None) -> None:
        """Score the hops' candidates with ``rejection`` unless they already are."""
        if self.scored_by is not rejection or rejection is None:
            score(self.hops, model, rejection)
            self.scored_by = rejection


class RecordingObserver(WindowObserver):
    """A :class:`WindowObserver` with no rejection that keeps every hop it observes."""

    def __init__(self, model: BehaviourModel, config: RecogniserConfig, joint_names):
        super().__init__(model, config, None, joint_names)
        self.hops: list[Hop] = []

    def observe(self, times: np.ndarray, positions: np.ndarray, now: float) -> Observation:
        observation = super().observe(times, positions, now)
        self.hops.append(Hop(now, observation.reason, observation.candidates))
        return observation


class ReplayObserver(WindowObserver):
    """Answers each hop from a record, with candidates rescored by ``rejection``."""

    def __init__(
        self,
        model: BehaviourModel,
        config: RecogniserConfig,
        joint_names,
        hops: Iterable[Hop],
        rejection: MimeRejection | None,
    ):
        super().__init__(model, config, rejection, joint_names)
        self._hops = {hop.time: hop for hop in hops}

    def observe(self, times: np.ndarray, positions: np.ndarray, now: float) -> Observation:
        hop = self._hops[now]
        if not hop.candidates:
            return Observation(hop.reason, None, (), self.config.window)
        return select(hop.scored, (), self.threshold, self.config.window)


def _stream_with(observer_factory: Callable[[tuple[str, ...]], WindowObserver], model, config):
    def make() -> DecisionMaker:
        stream = DecisionMaker(model, config, JOINTS, rejection=None)
        stream.observer = observer_factory(stream.joint_names)
        return stream

    return make


def record(case: Case, model: BehaviourModel, config: RecogniserConfig) -> Recording:
    """Every hop of ``case`` through the service's path, with no rejection, labelled."""
    observers: list[RecordingObserver] = []

    def factory(names):
        observer = RecordingObserver(model, config, names)
        observers.append(observer)
        return observer

    run_service(case.track, model, config, streams=_stream_with(factory, model, config))
    hops = observers[0].hops if observers else []
    recording = Recording(case, hops)
    recording.labels = [label_candidates(case, hop, model.classes) for hop in hops]
    return recording


def replay(
    recording: Recording,
    model: BehaviourModel,
    config: RecogniserConfig,
    rejection: MimeRejection | None,
) -> ServiceRun:
    """Replay a recorded case through the service's path, its candidates rescored by
    ``rejection`` and kept at ``config.rejection_threshold``."""

    def factory(names):
        return ReplayObserver(model, config, names, recording.hops, rejection)

    recording.rescore(model, rejection)
    if recording.encoded is None:
        recording.encoded = payloads(recording.case.track)
    return run_service(
        recording.case.track,
        model,
        config,
        streams=_stream_with(factory, model, config),
        encoded=recording.encoded,
    )


def label_candidates(case: Case, hop: Hop, classes: tuple[str, ...]) -> np.ndarray:
    """The labels of one hop's candidates (module docstring); ``classes`` names the leaders."""
    labels = np.full(len(hop.candidates), -1, dtype=int)
    now = hop.time
    for k, candidate in enumerate(hop.candidates):
        start = now - candidate.scale
        label = 0
        for mime in case.mimes:
            stroke = mime.end - mime.start
            overlap = min(now, mime.end) - max(start, mime.start)
            need = STROKE_OVERLAP * min(candidate.scale, max(stroke, 1e-3))
            if overlap >= need and now <= mime.end + AFTER_STROKE:
                label = int(classes[candidate.leader] == mime.behaviour)
                break
            if now >= mime.episode_start and start <= mime.episode_end + AFTER_STROKE:
                label = -1
        labels[k] = label
    return labels
