"""The recogniser's vocabulary: behaviour names, why a window is no gesture, a decision.

These are the contracts the rest of pantomime reads (style rule 11): the service's failsafe
reacts to :attr:`Reason.TRACKING_LOST`, the wire payload carries :class:`Decision` s, the
operator's console shows the reasons. They are defined once, here, and compared as values,
never as string literals copied into another module.

Behaviours are data: a behaviour library may add one (any label of its flights), so a
behaviour is a ``str``. The five of the seed's quadrotor set are named constants, and
:data:`NO_GESTURE` is the outcome that never moves the drone.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

TAKE_OFF, LAND, HOVER, SUMMON, CIRCLE = "take_off", "land", "hover", "summon", "circle"
BEHAVIOURS: tuple[str, ...] = (TAKE_OFF, LAND, HOVER, SUMMON, CIRCLE)
"""The seed's quadrotor behaviours (a library may hold others)."""
NO_GESTURE = "no_gesture"
"""The outcome for still or aimless motion: it never moves the drone."""


class Reason(StrEnum):
    """Why a window's observation is all no gesture (``CLASSIFIED``: it is not).

    ``TRACKING_LOST``: the person (their shoulders, neck or torso) is not tracked now, the
    one reason the service's failsafe hovers on; ``HAND_LOST``: the person is, but no hand
    is tracked well enough to classify; ``NOT_A_MIME``: classified, and the learnt rejection
    (:mod:`recogniser.rejection`) says it is everyday motion, not a mime.
    """

    CLASSIFIED = ""
    WARMING_UP = "warming up"
    TRACKING_LOST = "tracking lost"
    HAND_LOST = "hand not tracked"
    ARMS_AT_REST = "arms at rest"
    BOTH_HANDS_RAISED = "both hands raised"
    TOO_FAST = "too fast"
    NOT_A_MIME = "not a mime"


@dataclass(frozen=True)
class Decision:
    """What the stream concludes after one window.

    Attributes
    ----------
    time : float
        Time of the newest frame in the window (seconds, the frames' clock).
    behaviour : str
        The current behaviour after this window, or :data:`NO_GESTURE`.
    candidate : str
        The leader of the weighted vote at this window (may not yet be current).
    probabilities : dict
        Weighted vote per behaviour and :data:`NO_GESTURE` (sums to 1).
    window_start, window_end : float
        The classified span.
    changed : bool
        True when ``behaviour`` differs from the previous decision's.
    joint : str or None
        The isolated body part, if any.
    reason : Reason
        Why the window itself was no gesture (:attr:`Reason.CLASSIFIED` if it was classified).
    """

    time: float
    behaviour: str
    candidate: str
    probabilities: dict[str, float]
    window_start: float
    window_end: float
    changed: bool
    joint: str | None = None
    reason: Reason = Reason.CLASSIFIED

    @property
    def confidence(self) -> float:
        return self.probabilities[self.behaviour]


@dataclass
class StreamStats:
    """Counters of one stream: frames taken and refused, windows, changes, reasons, and the
    tracking gaps after which it started again."""

    frames: int = 0
    rejected_frames: int = 0  # out of order, duplicated, malformed
    windows: int = 0
    decisions_changed: int = 0
    reasons: dict[Reason, int] = field(default_factory=dict)
    gaps: int = 0
