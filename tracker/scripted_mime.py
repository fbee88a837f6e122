"""A scripted person who mimes quadrotor behaviours: the demo's and the tests' stand-in tracker.

The person stands about 2.5 m in front of the camera, facing it, and performs a sequence of
mimes with the right hand (the hand *is* the quadrotor), each as a gesture has it
(preparation, stroke, retraction; seed 3.1): idle with arms at rest, raise the hand to the
mime's start, perform the stroke, hold briefly, lower the hand, idle again.

Strokes, relative to the torso in the canonical frame (x right, y up, z towards the camera):

* ``take_off``: the hand rises from chest height to above the head;
* ``land``: it sinks from above the head to the lower chest;
* ``hover``: it is held still at chest height, in front of the body;
* ``summon``: it starts at arm's length in front and comes back towards the body (-z);
* ``circle``: it draws a horizontal circle in front of the chest.

Realism: every parameter (speed, size, pauses) varies per mime; joints carry Gaussian
tracking noise, the body sways slowly, and frames arrive with timing jitter. Seeded.
Everything here is numpy; no camera, no I/O.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from recogniser.joints import JOINTS
from recogniser.track import JointTrack

# Skeleton offsets from the torso (metres), for a person facing the camera: their left is +x.
_BODY = {
    "head": (0.0, 0.55, 0.0),
    "neck": (0.0, 0.33, 0.0),
    "shoulder_left": (0.18, 0.30, 0.0),
    "shoulder_right": (-0.18, 0.30, 0.0),
    "torso": (0.0, 0.0, 0.0),
}
_REST_HAND = {"left": (0.22, -0.28, 0.05), "right": (-0.22, -0.28, 0.05)}
_UPPER_ARM = 0.28


@dataclass(frozen=True)
class MimeSegment:
    """When one mime's stroke happened, as ground truth for evaluation."""

    behaviour: str
    start: float  # stroke start (s)
    end: float  # stroke end (s)


def _smooth(s: np.ndarray) -> np.ndarray:
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10 - 15 * s + 6 * s**2)


def _line(a, b, n: int) -> np.ndarray:
    s = _smooth(np.linspace(0.0, 1.0, n))[:, None]
    return np.asarray(a) + s * (np.asarray(b) - np.asarray(a))


def _stroke(behaviour: str, n: int, rng: np.random.Generator) -> np.ndarray:
    """The right hand's path (n, 3) relative to the torso for one stroke."""
    x = -0.15 + rng.uniform(-0.05, 0.05)
    forward = rng.uniform(0.25, 0.35)
    if behaviour == "take_off":
        return _line((x, rng.uniform(0.12, 0.2), forward), (x, rng.uniform(0.5, 0.65), forward), n)
    if behaviour == "land":
        return _line((x, rng.uniform(0.5, 0.65), forward), (x, rng.uniform(0.12, 0.2), forward), n)
    if behaviour == "hover":
        return np.tile((x, rng.uniform(0.2, 0.3), forward), (n, 1))
    if behaviour == "summon":
        height = rng.uniform(0.2, 0.3)
        return _line((x, height, rng.uniform(0.45, 0.55)), (x, height, rng.uniform(0.1, 0.18)), n)
    if behaviour == "circle":
        radius = rng.uniform(0.12, 0.2)
        sense = rng.choice([-1.0, 1.0])
        phase = rng.uniform(0, 2 * np.pi) + sense * np.linspace(0, 2 * np.pi, n)
        centre = np.array((x, rng.uniform(0.2, 0.3), forward + 0.05))
        return centre + radius * np.column_stack([np.cos(phase), np.zeros(n), np.sin(phase)])
    raise ValueError(f"no mime is scripted for {behaviour!r}")


_STROKE_SECONDS = {
    "take_off": (1.2, 2.0),
    "land": (1.2, 2.0),
    "hover": (2.0, 3.0),
    "summon": (1.0, 1.6),
    "circle": (1.8, 2.6),
}


def _arm(shoulder: np.ndarray, hand: np.ndarray, side: float) -> tuple[np.ndarray, np.ndarray]:
    """Elbow and wrist for a hand position: the elbow drops below the shoulder-hand line."""
    middle = 0.5 * (shoulder + hand)
    reach = np.linalg.norm(hand - shoulder, axis=-1, keepdims=True)
    sag = np.sqrt(np.clip(_UPPER_ARM**2 - (reach / 2) ** 2, 0.0, None))
    elbow = middle + sag * np.array([side * 0.4, -0.9, 0.0]) / np.hypot(0.4, 0.9)
    wrist = hand + 0.07 * (elbow - hand) / np.maximum(
        np.linalg.norm(elbow - hand, axis=-1, keepdims=True), 1e-6
    )
    return elbow, wrist


def scripted_session(
    behaviours: Sequence[str] = ("take_off", "hover", "circle", "summon", "land"),
    rate: float = 30.0,
    idle: tuple[float, float] = (1.5, 2.5),
    noise: float = 0.01,
    sway: float = 0.02,
    jitter: float = 0.003,
    random_state: int | np.random.Generator | None = 0,
) -> tuple[JointTrack, list[MimeSegment]]:
    """A person miming ``behaviours`` in turn, as a full upper-body joint track.

    Parameters
    ----------
    behaviours : sequence of str
        Mimes to perform, in order (each from :data:`recogniser.synthetic_flights.BEHAVIOURS`).
    rate : float
        Nominal frames per second.
    idle : (float, float)
        Range of the rest pause before each mime and at the end (s).
    noise : float
        Per-joint Gaussian tracking noise std (m).
    sway : float
        Std of the slow whole-body sway (m).
    jitter : float
        Std of the frame timing jitter (s).
    random_state : int or Generator

    Returns
    -------
    track : JointTrack
        All canonical joints, ``source="scripted"``.
    segments : list of MimeSegment
        Ground truth: each stroke's behaviour and span.
    """
    rng = np.random.default_rng(random_state)
    dt = 1.0 / rate
    right: list[np.ndarray] = []
    segments: list[MimeSegment] = []
    rest = np.array(_REST_HAND["right"])

    def hold(point: np.ndarray, seconds: float) -> None:
        right.append(np.tile(point, (max(int(seconds * rate), 1), 1)))

    def move(a: np.ndarray, b: np.ndarray, seconds: float) -> None:
        right.append(_line(a, b, max(int(seconds * rate), 2)))

    for behaviour in behaviours:
        hold(rest, rng.uniform(*idle))
        stroke = _stroke(behaviour, int(rng.uniform(*_STROKE_SECONDS[behaviour]) * rate), rng)
        move(rest, stroke[0], rng.uniform(0.5, 0.8))  # preparation
        hold(stroke[0], rng.uniform(0.2, 0.4))
        start = sum(len(p) for p in right) * dt
        right.append(stroke)
        segments.append(MimeSegment(behaviour, start, start + len(stroke) * dt))
        hold(stroke[-1], rng.uniform(0.2, 0.5))
        move(stroke[-1], rest, rng.uniform(0.5, 0.8))  # retraction
    hold(rest, rng.uniform(*idle))

    hand_right = np.concatenate(right)
    n = len(hand_right)
    times = np.arange(n) * dt + rng.normal(0.0, jitter, n).clip(-0.4 * dt, 0.4 * dt)
    positions = np.empty((n, len(JOINTS), 3))
    index = {name: i for i, name in enumerate(JOINTS)}
    for name, offset in _BODY.items():
        positions[:, index[name]] = offset
    positions[:, index["hand_right"]] = hand_right
    positions[:, index["hand_left"]] = _REST_HAND["left"]
    for side, sign in (("left", 1.0), ("right", -1.0)):
        elbow, wrist = _arm(
            positions[:, index[f"shoulder_{side}"]], positions[:, index[f"hand_{side}"]], sign
        )
        positions[:, index[f"elbow_{side}"]] = elbow
        positions[:, index[f"wrist_{side}"]] = wrist
    # The person stands 2.5 m from the camera, torso 0.1 m below it; sway moves the whole body.
    body_sway = _sway(n, sway, rate, rng)
    positions += np.array([0.0, -0.1, -2.5]) + body_sway[:, None, :]
    positions += rng.normal(0.0, noise, positions.shape)
    track = JointTrack(times, positions, JOINTS, label=None, subject="scripted", source="scripted")
    return track, segments


def _sway(n: int, std: float, rate: float, rng: np.random.Generator) -> np.ndarray:
    """Slow whole-body sway (n, 3): a sum of low-frequency sinusoids."""
    t = np.arange(n) / rate
    sway = np.zeros((n, 3))
    for axis in (0, 2):
        for _ in range(3):
            frequency = rng.uniform(0.05, 0.3)
            sway[:, axis] += np.sin(2 * np.pi * frequency * t + rng.uniform(0, 2 * np.pi))
    return std * sway / np.sqrt(3)
