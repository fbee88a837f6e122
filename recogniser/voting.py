"""Sequential decisions from window observations: Hanning-weighted vote, hysteresis, dwell.

The model (seed section 3.5, figure 3.5, and the additions a real system needs):

* Each classified window gives an **observation**: a probability vector over the labels
  (the behaviours and, last, no gesture).
* The last ``votes`` observations are combined with **Hanning weights**
  ``w = hanning(votes + 2)[1:-1]`` (the zero end points dropped): the middle of the recent
  past counts most, the oldest and newest least, so one odd window neither starts nor ends
  a behaviour. While fewer than ``votes`` observations exist, the newest ``n`` weights are
  used. The vote is ``p = sum_i w_i o_i / sum_i w_i``.
* **Hysteresis**: the current behaviour ends when its vote falls below ``exit_threshold``
  (the state becomes no gesture); a new leader becomes current only at ``enter_threshold``
  or more.
* **Dwell**: the leader must also have led (at or above ``enter_threshold``) for its dwell
  seconds, on the observations' clock, before it becomes current; any interruption restarts
  the clock.

Pure state, no I/O: :meth:`HanningVote.update` takes a time and an observation and returns
the :class:`Vote`.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

_EPS = 1e-9  # float slack on the dwell comparison (times are sums of hops)


@dataclass(frozen=True)
class Vote:
    """The outcome of one update.

    ``current`` is the decided label, ``leader`` the label with the largest weighted vote,
    ``weighted`` the vote per label, ``changed`` whether ``current`` changed at this update.
    """

    current: str
    leader: str
    weighted: np.ndarray
    changed: bool


class HanningVote:
    """Hanning-weighted voting with hysteresis and dwell over a fixed label set.

    Parameters
    ----------
    labels : sequence of str
        The labels of every observation, in order; ``rest`` must be one of them.
    rest : str
        The label that is current when nothing else is (no gesture).
    votes : int
        Observations combined.
    enter_threshold, exit_threshold : float
        Vote needed to become current, and below which the current label ends.
    dwell : float
        Seconds a leader must lead before it becomes current.
    dwell_by_label : mapping of str to float, optional
        Per-label dwell overrides.

    Examples
    --------
    >>> vote = HanningVote(("hover", "no_gesture"), "no_gesture", votes=1, dwell=0.0)
    >>> vote.update(0.0, np.array([0.9, 0.1])).current
    'hover'
    """

    def __init__(
        self,
        labels: Sequence[str],
        rest: str,
        votes: int,
        enter_threshold: float = 0.6,
        exit_threshold: float = 0.4,
        dwell: float = 0.3,
        dwell_by_label: Mapping[str, float] | None = None,
    ):
        if votes < 1:
            raise ValueError(f"votes must be at least 1, got {votes}")
        if not 0.0 <= exit_threshold <= enter_threshold <= 1.0:
            raise ValueError(
                "need 0 <= exit_threshold <= enter_threshold <= 1, got "
                f"{exit_threshold} and {enter_threshold}"
            )
        if rest not in labels:
            raise ValueError(f"the rest label {rest!r} is not among the labels {labels}")
        overrides = dict(dwell_by_label or {})
        if any(not value >= 0.0 for value in (dwell, *overrides.values())):
            raise ValueError(f"dwell must be >= 0 s, got {dwell} and {overrides}")
        self.labels = tuple(labels)
        self.rest = rest
        self.enter_threshold = enter_threshold
        self.exit_threshold = exit_threshold
        self.weights = np.hanning(votes + 2)[1:-1]
        self.dwell = np.array([overrides.get(label, dwell) for label in self.labels])
        self._rest = self.labels.index(rest)
        self._history: deque[np.ndarray] = deque(maxlen=votes)
        self._current = self._rest
        self._pending: int | None = None
        self._pending_since = 0.0

    @property
    def current(self) -> str:
        return self.labels[self._current]

    def reset(self) -> None:
        """Forget every observation and end the current label (e.g. after a tracking gap)."""
        self._history.clear()
        self._current = self._rest
        self._pending = None

    def update(
        self, time: float, observation: np.ndarray, extra_dwell: np.ndarray | None = None
    ) -> Vote:
        """Add one observation (probabilities over :attr:`labels`) at ``time`` seconds;
        ``extra_dwell`` (per label, seconds) lengthens the dwells for this update."""
        self._history.append(np.asarray(observation, dtype=float))
        weights = self.weights[-len(self._history) :]
        weighted = weights @ np.asarray(self._history) / weights.sum()
        leader = int(np.argmax(weighted))
        previous = self._current
        if self._current != self._rest and weighted[self._current] < self.exit_threshold:
            self._current = self._rest
        if leader != self._current and weighted[leader] >= self.enter_threshold:
            if self._pending != leader:
                self._pending, self._pending_since = leader, time
            dwell = self.dwell[leader] + (0.0 if extra_dwell is None else extra_dwell[leader])
            if time - self._pending_since >= dwell - _EPS:
                self._current, self._pending = leader, None
        else:
            self._pending = None
        return Vote(
            current=self.labels[self._current],
            leader=self.labels[leader],
            weighted=weighted,
            changed=self._current != previous,
        )
