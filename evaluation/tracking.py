"""The tracker model of the people generator: what a real tracker does to a person's motion.

Model
-----
Frames at ``rate`` (15-30 Hz drawn) with Gaussian timing jitter (0-6 ms, clipped to 40 % of a
frame period); each coordinate gets noise of standard deviation ``noise`` (1-3 cm), half of
its variance white and half an AR(1) process with a 0.2 s correlation time
(``x_k = a x_{k-1} + sqrt(1 - a^2) w_k``, ``a = exp(-dt / 0.2)``), because a tracker's
error drifts over a few frames rather than jumping every frame; single-frame spikes on the
arm joints (sd 8 cm, in up to 0.5 % of frames, the occasional wrong limb); drop-outs, a
Poisson number (0-3 a minute) of 0.1-1.0 s stretches with no frame at all (the person was
lost); losses of one hand and its wrist, 0-3 a minute of 0.1-0.5 s (occlusion); and the
joints the tracker sends (:data:`JOINT_SETS`): all of them (65 %), the thesis tracker's
(:data:`THESIS_JOINTS`: no torso, no wrists; 15 %), or all with the torso (10 %) or the neck
(10 %) listed but never sent, as a hub that lists every joint would forward them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from recogniser.joints import JOINTS

JOINT_SETS = ("full", "thesis", "torso unsent", "neck unsent")
THESIS_JOINTS = tuple(j for j in JOINTS if j not in ("torso", "wrist_left", "wrist_right"))
"""Head, neck, shoulders, elbows and hands: what the thesis's monocular tracker estimates."""


@dataclass(frozen=True)
class TrackerModel:
    """What the tracker does to the motion: frame rate, timing jitter, noise, losses."""

    rate: float = 30.0
    jitter: float = 0.0
    noise: float = 0.0
    spikes: float = 0.0
    gaps_per_minute: float = 0.0
    losses_per_minute: float = 0.0
    joint_set: str = "full"

    @classmethod
    def draw(cls, rng: np.random.Generator) -> TrackerModel:
        return cls(
            rate=float(rng.uniform(15.0, 30.0)),
            jitter=float(rng.uniform(0.0, 0.006)),
            noise=float(rng.uniform(0.01, 0.03)),
            spikes=float(rng.uniform(0.0, 0.005)),
            gaps_per_minute=float(rng.uniform(0.0, 3.0)),
            losses_per_minute=float(rng.uniform(0.0, 3.0)),
            joint_set=str(rng.choice(JOINT_SETS, p=[0.65, 0.15, 0.10, 0.10])),
        )


IDEAL_TRACKER = TrackerModel()
"""30 frames/s, no noise, no losses, every joint: for checking the ground truth itself."""


def observe(
    grid: np.ndarray, world: np.ndarray, tracker: TrackerModel, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """Sample motion on a fine time ``grid`` (every canonical joint, ``(N, J, 3)``) as the
    tracker sees it: frame times, frames (NaN where lost) and the joint names it sends."""
    end = grid[-1]
    period = 1.0 / tracker.rate
    times = np.arange(0.0, end, period)
    jitter = rng.normal(0.0, tracker.jitter, len(times))
    times = np.clip(times + np.clip(jitter, -0.4 * period, 0.4 * period), 0.0, end)
    times = times[np.concatenate([[True], np.diff(times) > 1e-6])]
    frames = _interpolate(grid, world, times)
    frames += _noise(times, frames.shape, tracker.noise, rng)
    frames += _spikes(frames.shape, tracker.spikes, rng)
    keep = _drop_outs(times, tracker.gaps_per_minute, (0.1, 1.0), rng)
    _hand_losses(times, frames, tracker.losses_per_minute, rng)
    names = JOINTS
    if tracker.joint_set == "thesis":
        names = THESIS_JOINTS
        frames = frames[:, [JOINTS.index(j) for j in names]]
    elif tracker.joint_set == "torso unsent":
        frames[:, JOINTS.index("torso")] = np.nan
    elif tracker.joint_set == "neck unsent":
        frames[:, JOINTS.index("neck")] = np.nan
    return times[keep], frames[keep], names


def _interpolate(grid: np.ndarray, values: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Linear interpolation of ``values`` on an evenly spaced ``grid`` at ``times``."""
    position = np.clip((times - grid[0]) / (grid[1] - grid[0]), 0, len(grid) - 1)
    low = np.minimum(np.floor(position).astype(int), len(grid) - 2)
    weight = (position - low)[:, None, None]
    return (1 - weight) * values[low] + weight * values[low + 1]


def _noise(times: np.ndarray, shape: tuple, std: float, rng: np.random.Generator) -> np.ndarray:
    """Half white, half AR(1) noise with a 0.2 s correlation time (variance ``std**2``)."""
    if std <= 0:
        return np.zeros(shape)
    white = rng.normal(0.0, std * np.sqrt(0.5), shape)
    steps = np.diff(times, prepend=times[0])
    keep = np.exp(-steps / 0.2)
    innovation = rng.normal(0.0, 1.0, shape)
    slow = np.empty(shape)
    slow[0] = innovation[0]
    for k in range(1, shape[0]):  # x_k = a x_{k-1} + sqrt(1 - a^2) w_k: unit stationary variance
        slow[k] = keep[k] * slow[k - 1] + np.sqrt(1 - keep[k] ** 2) * innovation[k]
    return white + std * np.sqrt(0.5) * slow


def _spikes(shape: tuple, rate: float, rng: np.random.Generator) -> np.ndarray:
    out = np.zeros(shape)
    if rate <= 0:
        return out
    arm = [JOINTS.index(j) for j in JOINTS if j.split("_")[0] in ("hand", "wrist", "elbow")]
    hit = rng.random((shape[0], len(arm))) < rate
    out[:, arm] = np.where(hit[..., None], rng.normal(0.0, 0.08, (shape[0], len(arm), 3)), 0.0)
    return out


def _drop_outs(
    times: np.ndarray, per_minute: float, seconds: tuple[float, float], rng: np.random.Generator
) -> np.ndarray:
    """Frames kept (False inside drop-outs, where the tracker sent nothing)."""
    keep = np.ones(len(times), bool)
    count = rng.poisson(per_minute * times[-1] / 60.0) if per_minute > 0 else 0
    for _ in range(count):
        start = rng.uniform(times[0], times[-1])
        keep &= ~((times >= start) & (times < start + rng.uniform(*seconds)))
    keep[0] = True  # a track needs frames; the first one is never lost
    return keep


def _hand_losses(
    times: np.ndarray, frames: np.ndarray, per_minute: float, rng: np.random.Generator
) -> None:
    count = rng.poisson(per_minute * times[-1] / 60.0) if per_minute > 0 else 0
    for _ in range(count):
        side = "left" if rng.random() < 0.5 else "right"
        start = rng.uniform(times[0], times[-1])
        lost = (times >= start) & (times < start + rng.uniform(0.1, 0.5))
        for joint in (f"hand_{side}", f"wrist_{side}"):
            frames[lost, JOINTS.index(joint)] = np.nan
