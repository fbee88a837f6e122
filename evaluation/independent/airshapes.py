"""Shapes drawn in the air that are not circles: confusers for the circle (and the rest).

Each shape is drawn as a person writes: a sequence of segments (straight edges, or one
smooth curve), the hand stopping briefly at each corner. Shapes (unit box, ``x`` to the
person's right, ``y`` up, as the person sees it):

``tick``, ``cross`` (two diagonals, the second drawn upwards after a sideways move along
the bottom), ``triangle``, ``square``
(aspect 0.7-1.3), ``zigzag`` (3-5 edges), ``wave`` (a sine, 1.5-2.5 periods), ``s_curve``
(the letter S: two opposite three-quarter arcs), ``letter_z``, ``letter_v``,
``letter_w``, ``letter_m`` (with slanted legs), ``star`` (a five-pointed star drawn in one
line), ``heart``, ``arrow`` (shaft and head), ``swipe`` (a sideways line, sagging up to
10 %). Apart from the square's sides, no shape has a vertical or towards-the-body
stroke (those would be mimes).

Drawing
-------
* size: largest extent 0.15-0.45 m (times reach ``k``), the same as the mimes;
* plane: facing the body's front (70 %), flat like a table top (15 %) or tipped back by
  20-50 degrees (15 %); about a random start corner and direction for closed polygons;
* centre lateral ``sign * [0, 0.20]``, up ``[-0.10, 0.30]``, forward ``[0.30, 0.45]``;
* timing: 0.35-0.8 s per segment times ``segments ** 0.8``, clipped to 0.8-3.2 s; each
  segment takes time in proportion to ``length ** 0.6`` (short edges are drawn slower per
  metre); each corner holds 0-10 % of the time; straight edges follow minimum jerk,
  smooth curves a plateau profile (ramp 0.1-0.3).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .episode import Stroke
from .mimes import FORWARD, LEFTWARD, UP, fitted
from .person import Person, side_sign
from .profiles import minimum_jerk, plateau

RIGHTWARD = -LEFTWARD


def _arc(
    centre: tuple[float, float], radius: float, start_deg: float, end_deg: float, n: int = 40
) -> np.ndarray:
    angle = np.radians(np.linspace(start_deg, end_deg, n))
    return np.stack([centre[0] + radius * np.cos(angle), centre[1] + radius * np.sin(angle)], -1)


def _edges(points: list[tuple[float, float]] | np.ndarray) -> list[np.ndarray]:
    points = np.asarray(points, dtype=float)
    return [points[i : i + 2] for i in range(len(points) - 1)]


def _polygon(rng: np.random.Generator, corners: np.ndarray) -> list[np.ndarray]:
    """A closed polygon from a random corner, either way round."""
    corners = np.roll(corners, -int(rng.integers(len(corners))), axis=0)
    if rng.random() < 0.5:
        corners = corners[::-1]
    return _edges(np.vstack([corners, corners[:1]]))


def _segments(rng: np.random.Generator, name: str) -> list[np.ndarray]:
    """The shape's segments (2D, unit box); a segment of more than two points is a curve."""
    if name == "tick":
        return _edges([(-0.3, 0.05), (-0.1, -0.25), (0.45, 0.45)])
    if name == "cross":
        return _edges([(-0.4, 0.4), (0.4, -0.4), (-0.4, -0.4), (0.4, 0.4)])
    if name == "triangle":
        angle = np.radians([90.0, 210.0, 330.0])
        return _polygon(rng, 0.5 * np.stack([np.cos(angle), np.sin(angle)], -1))
    if name == "square":
        aspect = rng.uniform(0.7, 1.3)
        corners = 0.5 * np.array([[-1, -aspect], [1, -aspect], [1, aspect], [-1, aspect]])
        return _polygon(rng, corners)
    if name == "zigzag":
        edges = int(rng.integers(3, 6))
        x = np.linspace(-0.5, 0.5, edges + 1)
        y = 0.25 * (-1.0) ** np.arange(edges + 1)
        return _edges(np.stack([x, y], -1))
    if name == "wave":
        periods = rng.uniform(1.5, 2.5)
        x = np.linspace(-0.5, 0.5, 120)
        return [np.stack([x, 0.2 * np.sin(2 * np.pi * periods * (x + 0.5))], -1)]
    if name == "s_curve":
        top = _arc((0.0, 0.25), 0.25, 20.0, 270.0)
        bottom = _arc((0.0, -0.25), 0.25, 90.0, -160.0)
        return [np.vstack([top, bottom[1:]])]
    if name == "letter_z":
        return _edges([(-0.4, 0.5), (0.4, 0.5), (-0.4, -0.5), (0.4, -0.5)])
    if name == "letter_v":
        return _edges([(-0.4, 0.5), (0.0, -0.5), (0.4, 0.5)])
    if name == "letter_w":
        return _edges([(-0.5, 0.4), (-0.25, -0.4), (0.0, 0.2), (0.25, -0.4), (0.5, 0.4)])
    if name == "letter_m":
        return _edges([(-0.5, -0.4), (-0.3, 0.4), (0.0, -0.1), (0.3, 0.4), (0.5, -0.4)])
    if name == "star":
        angle = np.radians(90.0 + 144.0 * np.arange(6))
        return _edges(0.5 * np.stack([np.cos(angle), np.sin(angle)], -1))
    if name == "heart":
        t = np.linspace(0.0, 2 * np.pi, 161)
        x = 16 * np.sin(t) ** 3
        y = 13 * np.cos(t) - 5 * np.cos(2 * t) - 2 * np.cos(3 * t) - np.cos(4 * t)
        curve = np.stack([x, y], -1) / 34.0
        return [curve[:81], curve[80:]]  # stop at the point at the bottom
    if name == "arrow":
        return _edges([(-0.5, 0.0), (0.5, 0.0), (0.25, 0.2), (0.5, 0.0), (0.25, -0.2)])
    if name == "swipe":
        sag = rng.uniform(0.0, 0.1)
        x = np.linspace(-0.5, 0.5, 60)
        return [np.stack([x, -sag * (1 - (2 * x) ** 2)], -1)]
    raise ValueError(f"unknown shape {name!r}; known: {', '.join(SHAPES)}")


SHAPES: tuple[str, ...] = (
    "tick",
    "cross",
    "triangle",
    "square",
    "zigzag",
    "wave",
    "s_curve",
    "letter_z",
    "letter_v",
    "letter_w",
    "letter_m",
    "star",
    "heart",
    "arrow",
    "swipe",
)


def _tabulate(
    rng: np.random.Generator, segments: list[np.ndarray]
) -> Callable[[np.ndarray], np.ndarray]:
    """A 2D path ``s -> (n, 2)`` through the segments with stops and dwells at the joins."""
    lengths = np.array([np.sum(np.linalg.norm(np.diff(seg, axis=0), axis=1)) for seg in segments])
    move = lengths**0.6
    dwell = rng.uniform(0.0, 0.10, size=len(segments) - 1) * move.sum()
    pieces = (
        np.concatenate([[move[0]], np.ravel(np.column_stack([dwell, move[1:]]))])
        if len(segments) > 1
        else move
    )
    edges = np.concatenate([[0.0], np.cumsum(pieces)]) / pieces.sum()
    curve_profile = plateau(float(rng.uniform(0.1, 0.3)))
    grid = np.linspace(0.0, 1.0, 4001)
    table = np.zeros((len(grid), 2))
    for i, seg in enumerate(segments):
        lo, hi = edges[2 * i], edges[2 * i + 1]
        steps = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(seg, axis=0), axis=1))])
        steps /= steps[-1]
        profile = minimum_jerk if len(seg) == 2 else curve_profile
        inside = (grid >= lo) & (grid <= hi)
        along = profile((grid[inside] - lo) / (hi - lo))
        table[inside] = np.stack(
            [np.interp(along, steps, seg[:, 0]), np.interp(along, steps, seg[:, 1])], -1
        )
        if i + 1 < len(segments):  # the dwell after this segment holds its last point
            dwelling = (grid > hi) & (grid < edges[2 * i + 2])
            table[dwelling] = seg[-1]

    def path(s: np.ndarray) -> np.ndarray:
        s = np.asarray(s, dtype=float)
        return np.stack([np.interp(s, grid, table[:, 0]), np.interp(s, grid, table[:, 1])], -1)

    return path


def draw_shape(
    rng: np.random.Generator, person: Person, side: int, name: str | None = None
) -> Stroke:
    """A non-circle shape drawn by hand ``side`` (a random one of :data:`SHAPES` if no name)."""
    if name is None:
        name = SHAPES[int(rng.integers(len(SHAPES)))]
    return fitted(rng, person, side, lambda shrink: _draw(rng, person, side, name, shrink))


def _draw(rng: np.random.Generator, person: Person, side: int, name: str, shrink: float) -> Stroke:
    k = person.scale
    segments = _segments(rng, name)
    every = np.vstack(segments)
    extent = float(np.max(every.max(axis=0) - every.min(axis=0)))
    middle = (every.max(axis=0) + every.min(axis=0)) / 2
    segments = [(seg - middle) / extent for seg in segments]
    size = rng.uniform(0.15, 0.45) * k * shrink
    kind = ("facing", "flat", "tipped")[int(rng.choice(3, p=[0.7, 0.15, 0.15]))]
    across = RIGHTWARD
    if kind == "facing":
        upward = UP
    elif kind == "flat":
        upward = FORWARD
    else:
        tip = np.radians(rng.uniform(20.0, 50.0))
        upward = np.cos(tip) * UP + np.sin(tip) * FORWARD
    centre = np.array(
        [
            side_sign(side) * rng.uniform(0.0, 0.20) * k,
            rng.uniform(-0.10, 0.30) * k,
            rng.uniform(0.30, 0.45) * k,
        ]
    )
    flat_path = _tabulate(rng, segments)
    seconds = float(np.clip(rng.uniform(0.35, 0.8) * len(segments) ** 0.8, 0.8, 3.2))

    def path(s: np.ndarray) -> np.ndarray:
        uv = flat_path(s) * size
        return centre + uv[:, :1] * across + uv[:, 1:] * upward

    detail = {"shape": name, "size_m": float(size), "plane": kind, "segments": len(segments)}
    return Stroke(
        name,
        side,
        seconds,
        path,
        detail,
        {"centre": centre},
        {"across": across, "upward": upward},
        hold_before=(0.0, 0.5),
        hold_after=(0.0, 0.6),
    )
