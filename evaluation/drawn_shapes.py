"""Shapes drawn in the air that mean nothing to the drone: negatives for the learnt rejection.

A person explaining something, or testing the system, draws ticks, crosses, triangles,
squares, zigzags, waves, S-curves, figures of eight and scribbled letters. They share what
makes a circle a circle to the k-NN (a curved planar path of mime size and speed) and must
not fly an orbit (issue 16: a real tick, MSR Action3D a08, was read as a circle). They are
the hard negatives of the circle and of the strokes.

How they were chosen: the shapes people draw in the air besides circles (the MSR Action3D
actions "draw x", "draw tick", "draw circle"; the strokes of letters and digits), each
reduced to a few straight or curved strokes; the figure of eight because it is a closed
loop that turns both ways; the wave and the zigzag because they are to-and-fro motions
whose newest stroke is a line. Never a circle or an ellipse, nor a single straight stroke
(which is a take-off, land or summon when mimed).

Model: a shape is a polyline or curve in a unit box, drawn facing the camera (60 %), flat
(20 %) or in any plane (20 %), 0.15-0.6 m across (scaled by height / 1.75 m), in 0.8-3.0 s,
either stopping at each corner (50 %: minimum jerk per stroke) or at a steady speed along
the path; placed in front of the miming shoulder as mimes are
(:func:`evaluation.flight_mimes.place_in_front`); with tremor. Sessions hold six shapes
between rests and everyday acts; each shape's episode (raising the hand, holds, lowering it:
:meth:`evaluation.people.Timeline.perform`) is a non-mime span named after the shape.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from . import everyday
from .body import Body
from .flight_mimes import place_in_front, random_unit, rotation_about
from .motion import samples, smoothstep, tremor
from .people import Person, Session, Timeline, observe_session
from .strokes import Stroke
from .tracking import TrackerModel

_SHAPES_KIND = 4
SHAPES = (
    "tick",
    "cross",
    "triangle",
    "square",
    "zigzag",
    "wave",
    "s curve",
    "figure eight",
    "letter",
)
SIZE = (0.15, 0.6)
SECONDS = (0.8, 3.0)


def outline(name: str, rng: np.random.Generator) -> tuple[np.ndarray, bool]:
    """The shape in a unit box ``(n, 2)`` (u right, v up) and whether it is made of straight
    strokes joined at corners (True) or is a curve (False)."""
    if name == "tick":
        return np.array([[-0.35, 0.1], [-0.1, -0.3], [0.45, 0.5]]), True
    if name == "cross":  # the second stroke drawn after returning through the air
        return np.array([[-0.5, 0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, -0.5]]), True
    if name == "triangle":
        return np.array([[0.0, 0.5], [0.5, -0.4], [-0.5, -0.4], [0.0, 0.5]]), True
    if name == "square":
        return np.array([[-0.5, 0.5], [0.5, 0.5], [0.5, -0.5], [-0.5, -0.5], [-0.5, 0.5]]), True
    if name == "zigzag":
        n = int(rng.integers(3, 6))
        u = np.linspace(-0.5, 0.5, n + 1)
        return np.column_stack([u, 0.4 * (-1.0) ** np.arange(n + 1)]), True
    if name == "letter":
        return rng.uniform(-0.5, 0.5, (int(rng.integers(4, 7)), 2)), True
    s = np.linspace(0.0, 1.0, 200)
    if name == "wave":
        periods = rng.uniform(1.5, 3.0)
        return np.column_stack([s - 0.5, 0.3 * np.sin(2 * np.pi * periods * s)]), False
    if name == "s curve":  # top to bottom, swinging right, left, right
        return np.column_stack([0.4 * np.sin(2 * np.pi * s), 0.5 - s]), False
    if name == "figure eight":
        t = 2 * np.pi * s
        return np.column_stack([0.5 * np.sin(t), 0.25 * np.sin(2 * t)]), False
    raise ValueError(f"unknown shape {name!r}; known: {', '.join(SHAPES)}")


def drawn_shape(name: str, body: Body, side: str, rng: np.random.Generator) -> Stroke:
    """One shape drawn by ``side``'s hand (module docstring), in the body frame."""
    points, corners = outline(name, rng)
    seconds = rng.uniform(*SECONDS)
    n = samples(seconds)
    if corners and rng.random() < 0.5:  # stop at every corner
        pieces = len(points) - 1
        u = np.linspace(0.0, pieces, n)
        k = np.minimum(u.astype(int), pieces - 1)
        s = smoothstep(u - k)[:, None]
        flat = points[k] + s * (points[k + 1] - points[k])
    else:  # a steady pace along the path
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
        at = smoothstep(np.linspace(0.0, 1.0, n)) * 0.3 + np.linspace(0.0, 1.0, n) * 0.7
        flat = np.column_stack([np.interp(at * arc[-1], arc, points[:, k]) for k in range(2)])
    draw = rng.random()
    if draw < 0.6:  # facing the camera: u to the person's right, v up
        axes = np.array([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
        plane = "frontal"
    elif draw < 0.8:  # flat: u to the right, v forward
        axes = np.array([[-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
        plane = "flat"
    else:
        turn = rotation_about(random_unit(rng), rng.uniform(0.0, np.pi))
        axes = np.array([[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]) @ turn.T
        plane = "any"
    size = rng.uniform(*SIZE) * min(body.scale, 1.0)
    path = size * flat @ axes
    path = place_in_front(path, body, side, rng)
    path = path + tremor(len(path), rng.uniform(0.001, 0.004), rng)
    return Stroke(name, path, {"plane": plane, "size": size, "seconds": seconds})


def shapes_session(seed: int, *, n_shapes: int = 6, tracker: TrackerModel | None = None) -> Session:
    """A person drawing ``n_shapes`` shapes (drawn at random) between rests and everyday acts."""
    rng = np.random.default_rng([int(seed), _SHAPES_KIND])
    person = Person.draw(rng)
    person = replace(person, side="left" if rng.random() < 0.5 else "right")
    drawn_tracker = TrackerModel.draw(rng)
    timeline = Timeline(person, rng)
    timeline.rest(rng.uniform(1.5, 2.5))
    for _ in range(n_shapes):
        if rng.random() < 0.3:
            timeline.act(everyday.choose_act(rng))
        timeline.rest(rng.uniform(0.3, 2.5))
        name = str(rng.choice(SHAPES))
        stroke = drawn_shape(name, person.body, person.side, rng)
        timeline.perform(stroke, holds=True, mime=False)
    timeline.rest(rng.uniform(1.5, 3.0))
    return observe_session(timeline, tracker or drawn_tracker, int(seed), source="shapes")
