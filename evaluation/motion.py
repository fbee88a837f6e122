"""Motion primitives of the people generator: a fine time grid, progress profiles, transfers,
holds with tremor.

Everything is sampled on one grid of :data:`DT` seconds; the tracker model resamples the
result at its own frame times, so no motion depends on a frame rate. Paths are arrays
``(n, 3)`` in the body frame (:mod:`evaluation.body`).
"""

from __future__ import annotations

import numpy as np

DT = 0.01
"""Seconds between samples of generated motion (100 Hz, above any tracker's rate)."""


def samples(seconds: float) -> int:
    """Samples for a motion of ``seconds`` (at least two, so it has a start and an end)."""
    return max(round(seconds / DT), 2)


def smoothstep(u: np.ndarray) -> np.ndarray:
    """Minimum-jerk progress 0 -> 1 (zero velocity and acceleration at both ends)."""
    u = np.clip(u, 0.0, 1.0)
    return u**3 * (10 - 15 * u + 6 * u**2)


def progress(n: int, rng: np.random.Generator) -> np.ndarray:
    """A monotone progress 0 -> 1 over ``n`` samples with a drawn speed profile.

    A blend of constant speed and minimum jerk (weight 0.4-1 on minimum jerk: some strokes
    start and stop abruptly), on a time warp ``u ** p``, ``p`` in 0.7-1.4 (some accelerate
    through the stroke, some slow down).
    """
    u = np.linspace(0.0, 1.0, n) ** rng.uniform(0.7, 1.4)
    weight = rng.uniform(0.4, 1.0)
    return (1.0 - weight) * u + weight * smoothstep(u)


def transfer(
    start: np.ndarray, end: np.ndarray, seconds: float, rng: np.random.Generator
) -> np.ndarray:
    """A hand moving from ``start`` to ``end`` by minimum jerk, bowed sideways by up to 5 cm
    (hands travel on arcs, not rulers)."""
    start, end = np.asarray(start, float), np.asarray(end, float)
    n = samples(seconds)
    s = smoothstep(np.linspace(0.0, 1.0, n))[:, None]
    bow = rng.normal(size=3)
    chord = end - start
    length = float(np.linalg.norm(chord))
    if length > 1e-9:
        bow -= (bow @ chord) / length**2 * chord
    bow *= rng.uniform(0.0, min(0.05, 0.3 * length)) / max(float(np.linalg.norm(bow)), 1e-9)
    return start + s * chord + np.sin(np.pi * s) * bow


def tremor(n: int, amplitude: float, rng: np.random.Generator) -> np.ndarray:
    """Physiological tremor ``(n, 3)``: two sinusoids per axis at 5-11 Hz, ``amplitude`` m."""
    t = np.arange(n)[:, None] * DT
    waves = np.zeros((n, 3))
    for _ in range(2):
        frequency = rng.uniform(5.0, 11.0, 3)
        waves += np.sin(2 * np.pi * frequency * t + rng.uniform(0, 2 * np.pi, 3))
    return amplitude / 2.0 * waves


def hold(
    point: np.ndarray, seconds: float, rng: np.random.Generator, drift: float = 0.005
) -> np.ndarray:
    """A hand held at ``point``: tremor of 1-3 mm and a slow drift of up to ``drift`` m."""
    n = samples(seconds)
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    wander = smoothstep(np.linspace(0.0, 1.0, n))[:, None] * direction * rng.uniform(0.0, drift)
    return np.asarray(point, float) + wander + tremor(n, rng.uniform(0.001, 0.003), rng)


def unit(vector: np.ndarray) -> np.ndarray:
    vector = np.asarray(vector, float)
    return vector / np.linalg.norm(vector)


def horizontal_direction(rng: np.random.Generator) -> np.ndarray:
    """A random unit vector in the body frame's horizontal plane."""
    angle = rng.uniform(0, 2 * np.pi)
    return np.array([np.cos(angle), 0.0, np.sin(angle)])
