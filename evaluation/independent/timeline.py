"""The script of a session: what the body does, sampled finely, chunk after chunk.

A :class:`Timeline` holds five channels sampled at :data:`RATE` (200 samples/s, fine
enough that a tracker's frames can be interpolated from it to well under a millimetre):

* ``hands`` ``(n, 2, 3)``: where each hand (left, right) should be, level body frame;
* ``root`` ``(n, 3)``: the floor point under the person, world frame (``y`` = the bob of a
  walking gait);
* ``yaw`` (rad): which way the person faces (0 = the camera);
* ``lean`` (rad): the trunk pitched forward about the hips;
* ``nod`` (rad): the head bent forward (looking at a phone or a watch).

Acts append chunks. A chunk lasts a whole number of samples; its channels are functions of
the chunk's normalised time ``s = k / n`` (``k = 0 .. n-1``), and the value at ``s = 1``
becomes the state the next chunk starts from, so motion is continuous from chunk to
chunk. Times are exact multiples of ``1 / RATE``, which is what the ground truth uses.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, replace

import numpy as np

from .profiles import Profile, minimum_jerk

RATE = 200.0
"""Samples per second of the script."""

Channel = Callable[[np.ndarray], np.ndarray]


@dataclass(frozen=True)
class BodyState:
    """The body at one instant (see the module docstring for the channels)."""

    hands: np.ndarray
    root: np.ndarray
    yaw: float
    lean: float
    nod: float


def glide(
    start: np.ndarray,
    end: np.ndarray,
    profile: Profile = minimum_jerk,
    bow: np.ndarray | None = None,
) -> Channel:
    """From ``start`` to ``end`` along ``profile``, bulging by ``bow`` at mid-way (hands
    travel on gentle arcs, not straight lines)."""
    start, end = np.asarray(start, dtype=float), np.asarray(end, dtype=float)

    def channel(s: np.ndarray) -> np.ndarray:
        p = profile(s).reshape((-1,) + (1,) * start.ndim)
        out = start + (end - start) * p
        if bow is not None:
            out = out + np.asarray(bow) * np.sin(np.pi * p)
        return out

    return channel


class Timeline:
    """Channels of a session, built chunk by chunk."""

    def __init__(self, state: BodyState):
        self.state = state
        self.samples = 0
        self._chunks: list[dict[str, np.ndarray]] = []

    @property
    def now(self) -> float:
        """Seconds from the timeline's start to where the next chunk begins."""
        return self.samples / RATE

    def add(
        self,
        seconds: float,
        hands: Channel | None = None,
        root: Channel | None = None,
        yaw: Channel | None = None,
        lean: Channel | None = None,
        nod: Channel | None = None,
    ) -> tuple[float, float]:
        """Append a chunk of ``seconds`` (rounded to whole samples, at least one); channels
        left ``None`` hold their current value. Returns the chunk's start and end time."""
        n = max(1, round(seconds * RATE))
        s = np.arange(n) / n
        one = np.ones(1)
        start = self.now
        chunk: dict[str, np.ndarray] = {}
        values: dict[str, object] = {}
        for name, fn in (
            ("hands", hands),
            ("root", root),
            ("yaw", yaw),
            ("lean", lean),
            ("nod", nod),
        ):
            current = np.asarray(getattr(self.state, name), dtype=float)
            if fn is None:
                chunk[name] = np.broadcast_to(current, (n, *current.shape)).copy()
                values[name] = getattr(self.state, name)
            else:
                chunk[name] = np.asarray(fn(s), dtype=float).reshape(n, *current.shape)
                last = np.asarray(fn(one), dtype=float).reshape(current.shape)
                values[name] = last if current.ndim else float(last)
        self._chunks.append(chunk)
        self.samples += n
        self.state = replace(self.state, **values)  # type: ignore[arg-type]
        return start, self.now

    def hold(self, seconds: float) -> tuple[float, float]:
        return self.add(seconds)

    def move_hands(
        self,
        seconds: float,
        targets: Mapping[int, np.ndarray],
        profile: Profile = minimum_jerk,
        bow: float = 0.0,
        rng: np.random.Generator | None = None,
        **body: Channel | None,
    ) -> tuple[float, float]:
        """Move hands (``targets``: hand index -> level-frame point) on gentle arcs: each arc
        bulges by up to ``bow`` of the distance, upward-outward if no ``rng`` is given."""
        start = self.state.hands.copy()
        end = start.copy()
        for side, target in targets.items():
            end[side] = target
        arc = np.zeros((2, 3))
        for side in (0, 1):
            span = end[side] - start[side]
            length = float(np.linalg.norm(span))
            if length < 1e-6 or bow == 0.0:
                continue
            guess = rng.normal(size=3) if rng is not None else np.array([0.0, 1.0, 0.3])
            perpendicular = guess - span * (guess @ span) / length**2
            if np.linalg.norm(perpendicular) > 1e-9:
                arc[side] = perpendicular / np.linalg.norm(perpendicular) * bow * length
        return self.add(seconds, hands=glide(start, end, profile, arc), **body)

    def arrays(self) -> dict[str, np.ndarray]:
        """Every channel of the whole timeline, concatenated."""
        if not self._chunks:
            raise ValueError("the timeline is empty")
        return {k: np.concatenate([c[k] for c in self._chunks]) for k in self._chunks[0]}

    def truncate(self, seconds: float) -> None:
        """Cut the timeline to its first ``seconds`` (whole samples)."""
        keep = round(seconds * RATE)
        merged = self.arrays()
        self._chunks = [{k: v[:keep] for k, v in merged.items()}]
        self.samples = keep
