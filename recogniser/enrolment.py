"""Enrolment (optional): a person's own takes of the behaviours join the library, for them alone.

The default stays "no human examples": the classifier knows only the robot's flights. A user
who finds that the drone misreads their way of miming may enrol: they mime each behaviour
once or twice, and the windows of each take that read most like the behaviour they were
asked for join the k-NN's examples of that behaviour **for that user only**. Nothing else
changes: the temporal modes (the stacked PCA), the bias compensation, the learnt rejection
and its threshold, the vote and every gate are the library's.

Model
-----
For each take (a behaviour and the span in which the person was asked to mime it), the
take's frames are streamed through the front end with no rejection (:mod:`recogniser.
observe`: body frame, active hand, the readings of every window length). Of the windows
that lie within the take (ending in it, or up to ``after`` seconds later, and starting no
earlier than ``before`` seconds before it), the ``per_take`` that give the asked behaviour
the highest posterior are kept, at least ``spacing`` seconds apart (neighbouring hops see
nearly the same frames). Their normalised readings (the very paths the classifier
projects) are the user's examples; :func:`with_examples` appends their loadings to the
library's, labelled with the asked behaviour. A take in which no window was classified (the
hand never raised, tracking lost) is an :class:`EnrolmentError` naming it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from .config import RecogniserConfig
from .model import BehaviourModel
from .streaming import DecisionMaker
from .track import JointTrack


class EnrolmentError(ValueError):
    """A take that gave no example, with the reason the front end gave."""


@dataclass(frozen=True)
class Take:
    """One enrolment take: the behaviour asked for and when (seconds, the track's clock)."""

    behaviour: str
    start: float
    end: float

    def __post_init__(self) -> None:
        if not self.end > self.start:
            raise ValueError(f"a {self.behaviour} take must end after it starts")


@dataclass(frozen=True)
class Examples:
    """A user's enrolled examples: normalised readings ``(n, length, 3)`` and behaviours."""

    readings: np.ndarray
    behaviours: tuple[str, ...]

    def __post_init__(self) -> None:
        readings = np.asarray(self.readings, float)
        if readings.ndim != 3 or readings.shape[2] != 3 or len(readings) != len(self.behaviours):
            raise ValueError("examples need readings (n, length, 3), one behaviour each")
        if not np.isfinite(readings).all():
            raise ValueError("enrolled readings must be finite")
        object.__setattr__(self, "readings", readings)


def enrol(
    model: BehaviourModel,
    config: RecogniserConfig,
    track: JointTrack,
    takes: Sequence[Take],
    per_take: int = 2,
    before: float = 0.3,
    after: float = 0.3,
    spacing: float = 0.3,
) -> Examples:
    """The examples of ``takes`` in ``track`` (module docstring)."""
    unknown = sorted({t.behaviour for t in takes} - set(model.classes))
    if unknown:
        raise EnrolmentError(
            f"the library has no behaviour {', '.join(unknown)} (it has {', '.join(model.classes)})"
        )
    stream = DecisionMaker(model, config, track.joint_names, rejection=None)
    stream.observer.keep_readings = True
    seen: list[tuple[float, object]] = []  # (hop time, observation)
    for time, frame in zip(track.times, track.positions, strict=True):
        if stream.push(float(time), frame) is not None and stream.last_observation is not None:
            seen.append((float(time), stream.last_observation))
    readings, behaviours = [], []
    for take in takes:
        code = model.classes.index(take.behaviour)
        found, reasons = [], set()
        for now, observation in seen:
            if not take.start <= now <= take.end + after:
                continue
            reasons.add(str(observation.reason) or "classified")  # type: ignore[attr-defined]
            for candidate in observation.candidates:  # type: ignore[attr-defined]
                if now - candidate.scale >= take.start - before:
                    found.append((float(candidate.posterior[code]), now, candidate.reading))
        chosen: list[tuple[float, float, np.ndarray]] = []
        for score, now, reading in sorted(found, key=lambda f: -f[0]):
            if all(abs(now - other) >= spacing for _, other, _ in chosen):
                chosen.append((score, now, reading))
            if len(chosen) == per_take:
                break
        if not chosen:
            said = ", ".join(sorted(r for r in reasons if r)) or "no frames"
            raise EnrolmentError(
                f"the {take.behaviour} take at {take.start:.1f}-{take.end:.1f} s gave no "
                f"classified window ({said})"
            )
        readings += [reading for _, _, reading in chosen]
        behaviours += [take.behaviour] * len(chosen)
    return Examples(np.array(readings), tuple(behaviours))


def with_examples(model: BehaviourModel, examples: Examples) -> BehaviourModel:
    """``model`` with ``examples`` added to its k-NN library (their loadings, labelled)."""
    if examples.readings.shape[1] != model.length:
        raise ValueError(
            f"examples of {examples.readings.shape[1]} samples for a model of {model.length}"
        )
    codes = np.array([model.classes.index(b) for b in examples.behaviours], dtype=int)
    return replace(
        model,
        training_features=np.vstack([model.training_features, model.loadings(examples.readings)]),
        training_codes=np.concatenate([model.training_codes, codes]),
    )
