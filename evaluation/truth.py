"""Ground truth of a recording: the mimes it holds and the spans of non-mime motion.

Shared by the people generator (which writes it), the real-data cases (which derive it) and
the scorer (which reads it), so neither depends on the other.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any


@dataclass(frozen=True)
class MimeTruth:
    """One mime: its behaviour, its stroke and the whole episode around it.

    Attributes
    ----------
    behaviour : str
        The behaviour mimed (:data:`recogniser.types.BEHAVIOURS`).
    start, end : float
        The stroke (seconds, the track's clock): the motion that *is* the behaviour, without
        the preparation, holds and retraction around it.
    episode_start, episode_end : float
        From the hand leaving rest (or the previous act) to its return: emissions here that do
        not match the mime are reported as extras around mimes, not as false commands on
        everyday motion.
    hand : str
        The joint that mimes (``"hand_left"`` / ``"hand_right"``), ``""`` if unknown.
    detail : mapping
        How it was drawn (the generator's parameters: turns, plane, amplitude...).
    """

    behaviour: str
    start: float
    end: float
    episode_start: float
    episode_end: float
    hand: str = ""
    detail: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.episode_start <= self.start <= self.end <= self.episode_end:
            raise ValueError(
                f"{self.behaviour} mime: need episode_start <= start <= end <= episode_end, got "
                f"{self.episode_start:.3f}, {self.start:.3f}, {self.end:.3f}, "
                f"{self.episode_end:.3f}"
            )
        object.__setattr__(self, "detail", MappingProxyType(dict(self.detail)))

    def __reduce__(self):
        # A read-only mapping does not pickle; the recorded windows are cached as pickles.
        fields = (self.behaviour, self.start, self.end, self.episode_start, self.episode_end)
        return (type(self), (*fields, self.hand, dict(self.detail)))


@dataclass(frozen=True)
class NonMimeSpan:
    """A stretch of motion that is not a mime (walking, waving hello, an MSRC-12 gesture...).

    Every behaviour emitted inside it is a false command.
    """

    label: str
    start: float
    end: float

    def __post_init__(self) -> None:
        if not self.start <= self.end:
            raise ValueError(f"non-mime span {self.label!r} ends before it starts")

    @property
    def duration(self) -> float:
        return self.end - self.start
