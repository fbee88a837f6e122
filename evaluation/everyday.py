"""Everyday arm motion of the people generator: what people do between and around mimes.

Each act starts from wherever the hands are, does its thing and returns both hands to rest;
it returns its label (the ground truth of a non-mime span) and both hands' paths in the body
frame (:mod:`evaluation.body`) on the :data:`~evaluation.motion.DT` grid. ``side`` is the
hand the person would use (their dominant one, mostly). Walking moves the whole body and is
built by :mod:`evaluation.people`, which owns where the person stands.

Acts and their ranges (``s`` = height / 1.75 m)
* ``scratch head``: the hand at the side of the head, scratching 1-3 cm at 3-6 Hz for 1-3 s.
* ``wave hello``: the hand raised beside the head, waving 5-20 cm at 1.2-3 Hz for 1-3 s.
* ``point``: the arm stretched out 70 degrees either side of straight ahead, -15 to +35
  degrees up, held 0.5-2 s; a second point follows in 30 %.
* ``cross arms``: both hands to the opposite elbows, held 2-5 s.
* ``adjust glasses``: a fingertip push at the nose bridge for 0.3-0.8 s.
* ``look at watch``: the other wrist raised in front of the chest, held 1-2.5 s (a hard
  negative: it is a raised, still hand).
* ``gesticulate``: one or both hands wandering 5-15 cm at 0.5-2.5 Hz in front of the body
  for 1.5-4 s (talking with the hands).
* ``reach out``: reaching 85 % of the arm forward to take something and bringing it back to
  the chest (a hard negative: it is a pull towards the body).
* ``hands on hips``: both hands at the hips, 1-4 s.
* ``rest``: arms hanging, drifting a little, 0.5-4 s.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .body import SIDES, Body
from .motion import DT, hold, samples, transfer, unit

Hands = tuple[np.ndarray, np.ndarray]
"""Left and right hand positions (body frame)."""

ACT_WEIGHTS: dict[str, float] = {
    "scratch head": 1.0,
    "wave hello": 1.0,
    "point": 1.0,
    "cross arms": 1.0,
    "adjust glasses": 1.0,
    "look at watch": 0.7,
    "gesticulate": 1.0,
    "reach out": 0.7,
    "hands on hips": 0.5,
}
"""Relative frequency of each act (rest and walking are scheduled by the session)."""

REST = "rest"
WALK = "walk"


def _other(side: str) -> str:
    return "left" if side == "right" else "right"


class _Arms:
    """Both hands' paths being built sample by sample; the idle hand rests meanwhile."""

    def __init__(self, body: Body, hands: Hands, rng: np.random.Generator):
        self.body, self.rng = body, rng
        self.paths: dict[str, list[np.ndarray]] = {"left": [], "right": []}
        self.now = {"left": np.asarray(hands[0], float), "right": np.asarray(hands[1], float)}

    def _push(self, side: str, path: np.ndarray) -> None:
        self.paths[side].append(path)
        self.now[side] = path[-1]

    def both(self, left: np.ndarray, right: np.ndarray) -> None:
        n = min(len(left), len(right))
        self._push("left", left[:n])
        self._push("right", right[:n])

    def move(self, side: str, path: np.ndarray) -> None:
        """``side`` follows ``path``; the other hand holds where it is."""
        still = hold(self.now[_other(side)], len(path) * DT, self.rng)
        if side == "left":
            self.both(path, still)
        else:
            self.both(still, path)

    def go(self, side: str, target: np.ndarray, seconds: float) -> None:
        self.move(side, transfer(self.now[side], target, seconds, self.rng))

    def to_rest(self, seconds: float | None = None) -> None:
        """Both hands back to hanging at the sides (0.4-1.0 s unless ``seconds``)."""
        seconds = seconds if seconds is not None else self.rng.uniform(0.4, 1.0)
        self.both(
            transfer(self.now["left"], self.body.rest_hand("left"), seconds, self.rng),
            transfer(self.now["right"], self.body.rest_hand("right"), seconds, self.rng),
        )

    def result(self) -> Hands:
        return np.concatenate(self.paths["left"]), np.concatenate(self.paths["right"])


def _oscillate(
    centre: np.ndarray, axis: np.ndarray, size: float, hz: float, seconds: float
) -> np.ndarray:
    t = np.arange(samples(seconds)) * DT
    return centre + np.sin(2 * np.pi * hz * t)[:, None] * size * unit(axis)


def scratch_head(body: Body, side: str, rng: np.random.Generator, arms: _Arms) -> None:
    sign, s = SIDES[side], body.scale
    spot = body.head + np.array([sign * 0.08 * s, 0.03 * s, -0.02 * s])
    arms.go(side, spot, rng.uniform(0.4, 0.8))
    axis = rng.normal(size=3)
    arms.move(
        side, _oscillate(spot, axis, rng.uniform(0.01, 0.03), rng.uniform(3, 6), rng.uniform(1, 3))
    )


def wave_hello(body: Body, side: str, rng: np.random.Generator, arms: _Arms) -> None:
    sign, s = SIDES[side], body.scale
    spot = body.shoulder(side) + np.array(
        [sign * rng.uniform(0.05, 0.25), rng.uniform(0.15, 0.40) * s, rng.uniform(0.0, 0.25)]
    )
    arms.go(side, spot, rng.uniform(0.4, 0.8))
    size = rng.uniform(0.05, 0.20)
    path = _oscillate(
        spot, np.array([1.0, 0.0, 0.0]), size, rng.uniform(1.2, 3.0), rng.uniform(1, 3)
    )
    # The forearm pivots at the elbow: the hand dips at either end of the wave.
    path[:, 1] -= 0.5 * (path[:, 0] - spot[0]) ** 2 / max(body.forearm, 0.1)
    arms.move(side, path)


def point(body: Body, side: str, rng: np.random.Generator, arms: _Arms) -> None:
    for _ in range(2 if rng.random() < 0.3 else 1):
        azimuth = np.radians(SIDES[side] * rng.uniform(-70.0, 70.0))
        elevation = np.radians(rng.uniform(-15.0, 35.0))
        direction = np.array(
            [
                np.sin(azimuth) * np.cos(elevation),
                np.sin(elevation),
                np.cos(azimuth) * np.cos(elevation),
            ]
        )
        target = body.shoulder(side) + 0.9 * body.reach * direction
        arms.go(side, target, rng.uniform(0.4, 0.9))
        arms.move(side, hold(target, rng.uniform(0.5, 2.0), rng, drift=0.02))


def cross_arms(body: Body, side: str, rng: np.random.Generator, arms: _Arms) -> None:
    s = body.scale
    left = np.array([-0.9 * body.shoulder_half, body.torso_rise + 0.12 * s, 0.12 * s])
    right = np.array([0.9 * body.shoulder_half, body.torso_rise + 0.10 * s, 0.14 * s])
    seconds = rng.uniform(0.6, 1.0)
    arms.both(
        transfer(arms.now["left"], left, seconds, rng),
        transfer(arms.now["right"], right, seconds, rng),
    )
    seconds = rng.uniform(2.0, 5.0)
    arms.both(hold(left, seconds, rng, 0.02), hold(right, seconds, rng, 0.02))


def adjust_glasses(body: Body, side: str, rng: np.random.Generator, arms: _Arms) -> None:
    s = body.scale
    spot = body.head + np.array([SIDES[side] * 0.01, -0.02 * s, 0.09 * s])
    arms.go(side, spot, rng.uniform(0.4, 0.7))
    arms.go(side, spot + np.array([0.0, 0.01, -0.01]), rng.uniform(0.15, 0.3))
    arms.move(side, hold(arms.now[side], rng.uniform(0.15, 0.5), rng))


def look_at_watch(body: Body, side: str, rng: np.random.Generator, arms: _Arms) -> None:
    wrist = _other(side)
    s = body.scale
    spot = np.array(
        [
            SIDES[wrist] * -0.05,
            body.torso_rise + rng.uniform(0.05, 0.20) * s,
            rng.uniform(0.2, 0.35),
        ]
    )
    arms.go(wrist, spot, rng.uniform(0.4, 0.8))
    arms.move(wrist, hold(spot, rng.uniform(1.0, 2.5), rng, drift=0.02))


def gesticulate(body: Body, side: str, rng: np.random.Generator, arms: _Arms) -> None:
    seconds = rng.uniform(1.5, 4.0)
    n = samples(seconds)
    t = np.arange(n)[:, None] * DT
    paths = {}
    for hand in ("left", "right"):
        home = np.array(
            [SIDES[hand] * 0.15, body.torso_rise + rng.uniform(-0.05, 0.15), rng.uniform(0.2, 0.35)]
        )
        if hand != side and rng.random() < 0.5:
            paths[hand] = np.repeat(body.rest_hand(hand)[None], n, axis=0)
            continue
        wander = np.zeros((n, 3))
        for _ in range(3):
            wander += np.sin(
                2 * np.pi * rng.uniform(0.5, 2.5, 3) * t + rng.uniform(0, 2 * np.pi, 3)
            )
        paths[hand] = home + rng.uniform(0.05, 0.15) / 3.0 * wander
    seconds_in = rng.uniform(0.4, 0.7)
    arms.both(
        transfer(arms.now["left"], paths["left"][0], seconds_in, rng),
        transfer(arms.now["right"], paths["right"][0], seconds_in, rng),
    )
    arms.both(paths["left"], paths["right"])


def reach_out(body: Body, side: str, rng: np.random.Generator, arms: _Arms) -> None:
    s = body.scale
    target = body.shoulder(side) + np.array(
        [SIDES[side] * rng.uniform(-0.1, 0.2), -rng.uniform(0.0, 0.35) * s, 0.85 * body.reach]
    )
    arms.go(side, target, rng.uniform(0.4, 0.8))
    arms.move(side, hold(target, rng.uniform(0.2, 0.5), rng))
    chest = np.array([SIDES[side] * 0.1, body.torso_rise + 0.05 * s, 0.15 * s])
    arms.go(side, chest, rng.uniform(0.4, 0.8))
    arms.move(side, hold(chest, rng.uniform(0.2, 0.8), rng, drift=0.01))


def hands_on_hips(body: Body, side: str, rng: np.random.Generator, arms: _Arms) -> None:
    s = body.scale
    left = np.array([body.shoulder_half + 0.03, 0.02 * s, 0.0])
    right = np.array([-body.shoulder_half - 0.03, 0.02 * s, 0.0])
    seconds = rng.uniform(0.5, 0.9)
    arms.both(
        transfer(arms.now["left"], left, seconds, rng),
        transfer(arms.now["right"], right, seconds, rng),
    )
    seconds = rng.uniform(1.0, 4.0)
    arms.both(hold(left, seconds, rng, 0.02), hold(right, seconds, rng, 0.02))


ACTS: dict[str, Callable[[Body, str, np.random.Generator, _Arms], None]] = {
    "scratch head": scratch_head,
    "wave hello": wave_hello,
    "point": point,
    "cross arms": cross_arms,
    "adjust glasses": adjust_glasses,
    "look at watch": look_at_watch,
    "gesticulate": gesticulate,
    "reach out": reach_out,
    "hands on hips": hands_on_hips,
}


def everyday_act(
    label: str, body: Body, side: str, hands: Hands, rng: np.random.Generator
) -> Hands:
    """Both hands' paths for one act, starting at ``hands`` and ending at rest."""
    arms = _Arms(body, hands, rng)
    ACTS[label](body, side, rng, arms)
    arms.to_rest()
    return arms.result()


def rest(body: Body, hands: Hands, seconds: float, rng: np.random.Generator) -> Hands:
    """Arms hanging for ``seconds`` (after moving there if they are not)."""
    arms = _Arms(body, hands, rng)
    arms.to_rest(0.3)
    n = samples(seconds)
    arms.both(
        hold(body.rest_hand("left"), seconds, rng, 0.02)[:n],
        hold(body.rest_hand("right"), seconds, rng, 0.02)[:n],
    )
    return arms.result()


def choose_act(rng: np.random.Generator) -> str:
    labels = list(ACT_WEIGHTS)
    weights = np.array([ACT_WEIGHTS[label] for label in labels])
    return str(rng.choice(labels, p=weights / weights.sum()))
