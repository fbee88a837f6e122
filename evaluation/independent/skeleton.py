"""From a script to joint positions: the trunk, the head and two-bone arms.

Model
-----
* The trunk is rigid. It pivots forward by ``lean`` about the hip pivot; the torso, neck
  and shoulder joints are fixed points on it (:mod:`.person`); the head hangs from the neck
  and bends forward by ``nod``.
* Each arm is two bones (upper arm, forearm) and a hand offset. The hand joint is put
  exactly where the script says. The wrist lies ``hand_offset`` back from the hand, along
  the line from the elbow (two passes of: guess the wrist, solve the elbow, re-aim the
  wrist). The elbow solves the triangle shoulder-elbow-wrist in the plane that contains a
  pole pointing down, out to the arm's side (by the person's ``elbow_out``) and a little
  back, the way relaxed elbows hang. A raised hand lifts its shoulder by up to 3 cm.
* The person's own small motions, added to the script (not tracker noise): postural sway
  of the whole body (smooth wandering, :func:`wander`: standard deviation 3-10 mm, time
  constant 1-4 s), a wandering heading (1-2 degrees, 2 s), breathing (2-4 mm of the
  shoulders, neck and head at 0.2-0.33 Hz), and per hand a slow drift (1-3 mm, 0.3-0.8 s)
  plus physiological tremor (0.1-0.4 mm at 8-12 Hz).

:func:`render` gives world positions ``(n, 11, 3)`` in :data:`recogniser.joints.JOINTS`
order.
"""

from __future__ import annotations

import numpy as np
from scipy.signal import lfilter

from recogniser.joints import JOINTS

from .person import LEFT, RIGHT, Person, side_sign
from .scene import level_origin, rotation_y
from .timeline import RATE

_INDEX = {name: i for i, name in enumerate(JOINTS)}


def ornstein_uhlenbeck(
    rng: np.random.Generator, n: int, sigma: float, tau: float, dt: float, dims: int = 1
) -> np.ndarray:
    """A stationary OU process ``(n, dims)``: x' = g x + sqrt(1 - g^2) sigma w, g = e^(-dt/tau)."""
    g = np.exp(-dt / tau)
    shocks = rng.normal(size=(n, dims)) * sigma * np.sqrt(1.0 - g * g)
    start = rng.normal(size=(1, dims)) * sigma * g  # so that x[0] = g x[-1] + w, x[-1] stationary
    out, _ = lfilter([1.0], [1.0, -g], shocks, axis=0, zi=start)
    return out


def wander(
    rng: np.random.Generator, n: int, sigma: float, tau: float, dt: float, dims: int = 1
) -> np.ndarray:
    """Smooth random wandering ``(n, dims)`` of standard deviation ``sigma``: white noise
    through two first-order lags of time constant ``tau`` (a body's sway has a velocity;
    a plain OU process would jitter at every sample), after a burn-in of ``5 tau``."""
    burn = int(np.ceil(5 * tau / dt))
    g = np.exp(-dt / tau)
    white = rng.normal(size=(n + burn, dims))
    once = lfilter([1.0 - g], [1.0, -g], white, axis=0)
    twice = lfilter([1.0 - g], [1.0, -g], once, axis=0)[burn:]
    # stationary variance of unit white noise through two lags (1-g) / (1 - g z^-1)
    variance = (1 - g) ** 4 * (1 + g * g) / (1 - g * g) ** 3
    return twice * sigma / np.sqrt(variance)


def _lean(points: np.ndarray, lean: np.ndarray, pivot_drop: float) -> np.ndarray:
    """Points ``(n, ..., 3)`` on the upright trunk, pitched forward by ``lean`` ``(n,)``."""
    c = np.cos(lean).reshape((-1,) + (1,) * (points.ndim - 2))
    s = np.sin(lean).reshape(c.shape)
    y = points[..., 1] + pivot_drop
    z = points[..., 2]
    out = points.copy()
    out[..., 1] = c * y - s * z - pivot_drop
    out[..., 2] = s * y + c * z
    return out


def _unit(v: np.ndarray) -> np.ndarray:
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.maximum(norm, 1e-9)


def _elbow(
    shoulder: np.ndarray, wrist: np.ndarray, pole: np.ndarray, upper: float, fore: float
) -> np.ndarray:
    """Two-bone inverse kinematics: the elbow of an arm from ``shoulder`` to ``wrist``."""
    span = wrist - shoulder
    d = np.clip(np.linalg.norm(span, axis=-1), abs(upper - fore) + 1e-3, upper + fore - 1e-4)
    axis = _unit(span)
    bend = pole - axis * np.sum(pole * axis, axis=-1, keepdims=True)
    bend = _unit(bend)
    cos_a = np.clip((upper**2 + d**2 - fore**2) / (2 * upper * d), -1.0, 1.0)
    sin_a = np.sqrt(1.0 - cos_a**2)
    return shoulder + upper * (cos_a[:, None] * axis + sin_a[:, None] * bend)


def render(person: Person, channels: dict[str, np.ndarray], rng: np.random.Generator) -> np.ndarray:
    """World joint positions ``(n, 11, 3)`` for a script's channels (:mod:`.timeline`)."""
    hands = channels["hands"].copy()
    n = hands.shape[0]
    dt = 1.0 / RATE
    t = np.arange(n) * dt
    lean, nod = channels["lean"], channels["nod"]

    sway = wander(rng, n, rng.uniform(0.003, 0.010), rng.uniform(1.0, 4.0), dt, 2)
    yaw = channels["yaw"] + wander(rng, n, np.radians(rng.uniform(1, 2)), 2.0, dt)[:, 0]
    breath = rng.uniform(0.002, 0.004) * np.sin(
        2 * np.pi * rng.uniform(0.2, 0.33) * t + rng.uniform(0, 6.3)
    )
    for side in (LEFT, RIGHT):
        drift = wander(rng, n, rng.uniform(0.001, 0.003), rng.uniform(0.3, 0.8), dt, 3)
        tremor_freq = rng.uniform(8.0, 12.0)
        tremor = rng.uniform(0.0001, 0.0004) * np.sin(
            2 * np.pi * tremor_freq * t[:, None] + rng.uniform(0, 6.3, size=3)
        )
        hands[:, side] += drift + tremor

    drop = person.torso_above_hip
    level = np.zeros((n, len(JOINTS), 3))
    level[:, _INDEX["neck"]] = [0.0, person.neck_above_torso, 0.0]
    level[:, _INDEX["neck"], 1] += breath
    for side, name in ((LEFT, "shoulder_left"), (RIGHT, "shoulder_right")):
        shrug = (
            0.03
            * person.scale
            * np.clip(
                (hands[:, side, 1] - person.shoulder_above_torso) / (0.3 * person.scale), 0.0, 1.0
            )
        )
        level[:, _INDEX[name]] = [
            side_sign(side) * person.shoulder_half_width,
            person.shoulder_above_torso,
            0.0,
        ]
        level[:, _INDEX[name], 1] += breath + shrug
    level = _lean(level, lean, drop)
    # the head bends about the neck by nod, on top of the trunk's lean
    head_offset = np.array([0.0, person.head_above_neck, person.head_forward])
    bend = lean + nod
    head = np.stack(
        [
            np.zeros(n),
            np.cos(bend) * head_offset[1] - np.sin(bend) * head_offset[2],
            np.sin(bend) * head_offset[1] + np.cos(bend) * head_offset[2],
        ],
        -1,
    )
    level[:, _INDEX["head"]] = level[:, _INDEX["neck"]] + head

    up = np.stack([np.zeros(n), np.cos(lean), np.sin(lean)], -1)
    forward = np.stack([np.zeros(n), -np.sin(lean), np.cos(lean)], -1)
    for side, arm in ((LEFT, "left"), (RIGHT, "right")):
        shoulder = level[:, _INDEX[f"shoulder_{arm}"]]
        hand = hands[:, side]
        out = np.array([side_sign(side), 0.0, 0.0])
        pole = -up + person.elbow_out * out - 0.25 * forward
        wrist = hand - person.hand_offset * _unit(hand - shoulder)
        for _ in range(2):
            elbow = _elbow(shoulder, wrist, pole, person.upper_arm, person.forearm)
            wrist = hand - person.hand_offset * _unit(hand - elbow)
        elbow = _elbow(shoulder, wrist, pole, person.upper_arm, person.forearm)
        level[:, _INDEX[f"elbow_{arm}"]] = elbow
        level[:, _INDEX[f"wrist_{arm}"]] = wrist
        level[:, _INDEX[f"hand_{arm}"]] = hand

    rotation = rotation_y(yaw)  # (n, 3, 3)
    root = channels["root"].copy()
    root[:, [0, 2]] += sway
    origin = level_origin(person, root)
    return origin[:, None, :] + np.einsum("nij,nkj->nki", rotation, level)
