"""What a tracker makes of the motion: frame times, noise, losses and its joint set.

Three kinds of tracker, each with its own ranges (drawn once per session):

=====================  ===============  ===============  ===============
                       depth camera     webcam model     pose network
=====================  ===============  ===============  ===============
share of sessions      35 %             40 %             25 %
frame rate (frames/s)  30 (80 %) or 15  15, 24, 25, 30   24, 30, 60
white noise, trunk     2-6 mm           4-12 mm          3-8 mm
white noise, limbs     4-12 mm          8-30 mm          5-15 mm
depth noise factor     1-1.5            2-4              1.5-3
slow error (OU, limbs) 0-8 mm, 0.1-0.6 s  5-20 mm        3-12 mm
slow error (trunk)     a third of the limbs' in each
depth wander (whole)   none             0-30 mm, 0.5-2 s  0-10 mm, 0.5-2 s
scale error (whole)    none             0.90-1.10        0.95-1.05
smoothing (alpha)      0.35-1.0         0.5-1.0          0.6-1.0
joint sets             full 80 %,       all four,        full 50 %,
                       no_wrists 20 %   25 % each        no_torso 50 %
=====================  ===============  ===============  ===============

Joint sets: ``full`` (all 11), ``no_torso``, ``no_wrists`` and ``arms_head`` (neither:
head, neck, shoulders, elbows, hands, like the thesis tracker's state). A joint a tracker
does not send is left out of the track's joints (50 %) or sent as NaN throughout (50 %).

For every kind:

* frame times: ``k / rate`` plus jitter of 0-15 % of a frame (Gaussian, clipped to
  +-35 %); each frame dropped with probability 0-4 %; stalls (3-15 frames lost) at 0-1
  a minute; 15 % of sessions halve their frame rate for a stretch of 5-20 s (a webcam's
  exposure in poor light);
* the person lost (every joint NaN) 0-1.5 times a minute for 0.2-1.5 s;
* each elbow, wrist and hand occluded (NaN) 0-4 times a minute for 0.05-0.5 s (a wrist
  goes with its hand 70 % of the time);
* a joint outside the camera's field of view is NaN;
* outliers at 0-6 a minute: one limb joint jumps 5-30 cm for 1-4 frames;
* the smoothing is an exponential filter ``y = alpha x + (1 - alpha) y_prev`` restarted
  after each gap; the scale error multiplies every position about the camera (the depth
  ambiguity of one camera).

The exact positions at the same frame times (every joint, nothing lost) are the session's
*ideal* track, which the tests read the ground truth against.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from recogniser.joints import JOINTS

from .scene import Camera
from .skeleton import ornstein_uhlenbeck
from .timeline import RATE

JOINT_SETS: dict[str, tuple[str, ...]] = {
    "full": JOINTS,
    "no_torso": tuple(j for j in JOINTS if j != "torso"),
    "no_wrists": tuple(j for j in JOINTS if not j.startswith("wrist")),
    "arms_head": tuple(j for j in JOINTS if j != "torso" and not j.startswith("wrist")),
}

_LIMBS = tuple(i for i, j in enumerate(JOINTS) if j.split("_")[0] in ("elbow", "wrist", "hand"))


@dataclass(frozen=True)
class Tracker:
    """One tracker's settings (ranges in the module docstring)."""

    kind: str
    rate: float
    jitter: float
    drop: float
    stalls_per_minute: float
    slow_stretch: bool
    lost_per_minute: float
    occlusions_per_minute: float
    noise_trunk: float
    noise_limbs: float
    depth_factor: float
    slow_limbs: float
    slow_tau: float
    depth_wander: float
    scale: float
    alpha: float
    outliers_per_minute: float
    joint_set: str
    omit_missing: bool


def draw_tracker(rng: np.random.Generator) -> Tracker:
    kind = ("depth_camera", "webcam_model", "pose_network")[
        int(rng.choice(3, p=[0.35, 0.40, 0.25]))
    ]
    if kind == "depth_camera":
        rate = 30.0 if rng.random() < 0.8 else 15.0
        trunk, limbs, depth = (
            rng.uniform(0.002, 0.006),
            rng.uniform(0.004, 0.012),
            rng.uniform(1.0, 1.5),
        )
        slow, wander, scale, alpha = rng.uniform(0.0, 0.008), 0.0, 1.0, rng.uniform(0.35, 1.0)
        joint_set = "full" if rng.random() < 0.8 else "no_wrists"
    elif kind == "webcam_model":
        rate = float(rng.choice([15.0, 24.0, 25.0, 30.0]))
        trunk, limbs, depth = (
            rng.uniform(0.004, 0.012),
            rng.uniform(0.008, 0.030),
            rng.uniform(2.0, 4.0),
        )
        slow, wander = rng.uniform(0.005, 0.020), rng.uniform(0.0, 0.030)
        scale, alpha = rng.uniform(0.90, 1.10), rng.uniform(0.5, 1.0)
        joint_set = str(rng.choice(list(JOINT_SETS)))
    else:
        rate = float(rng.choice([24.0, 30.0, 60.0]))
        trunk, limbs, depth = (
            rng.uniform(0.003, 0.008),
            rng.uniform(0.005, 0.015),
            rng.uniform(1.5, 3.0),
        )
        slow, wander = rng.uniform(0.003, 0.012), rng.uniform(0.0, 0.010)
        scale, alpha = rng.uniform(0.95, 1.05), rng.uniform(0.6, 1.0)
        joint_set = "full" if rng.random() < 0.5 else "no_torso"
    return Tracker(
        kind=kind,
        rate=rate,
        jitter=rng.uniform(0.0, 0.15),
        drop=rng.uniform(0.0, 0.04),
        stalls_per_minute=rng.uniform(0.0, 1.0),
        slow_stretch=bool(rng.random() < 0.15),
        lost_per_minute=rng.uniform(0.0, 1.5),
        occlusions_per_minute=rng.uniform(0.0, 4.0),
        noise_trunk=float(trunk),
        noise_limbs=float(limbs),
        depth_factor=float(depth),
        slow_limbs=float(slow),
        slow_tau=rng.uniform(0.1, 0.6),
        depth_wander=float(wander),
        scale=float(scale),
        alpha=float(alpha),
        outliers_per_minute=rng.uniform(0.0, 6.0),
        joint_set=joint_set,
        omit_missing=bool(rng.random() < 0.5),
    )


def _intervals(
    rng: np.random.Generator,
    per_minute: float,
    seconds: tuple[float, float],
    start: float,
    end: float,
) -> list[tuple[float, float]]:
    count = rng.poisson(per_minute * (end - start) / 60.0)
    begins = rng.uniform(start, end, size=count)
    return [(b, b + rng.uniform(*seconds)) for b in begins]


def frame_times(rng: np.random.Generator, tracker: Tracker, start: float, end: float) -> np.ndarray:
    """When the tracker delivers frames within ``[start, end]`` (see the module docstring)."""
    period = 1.0 / tracker.rate
    nominal = start + np.arange(int(np.floor((end - start) / period)) + 1) * period
    jitter = np.clip(rng.normal(size=len(nominal)) * tracker.jitter, -0.35, 0.35) * period
    times = np.clip(nominal + jitter, start, end)
    keep = rng.random(len(times)) >= tracker.drop
    for a, b in _intervals(rng, tracker.stalls_per_minute, (3 * period, 15 * period), start, end):
        keep &= ~((times >= a) & (times < b))
    if tracker.slow_stretch:
        a = rng.uniform(start, end)
        b = a + rng.uniform(5.0, 20.0)
        inside = (times >= a) & (times < b)
        keep &= ~(inside & (np.arange(len(times)) % 2 == 1))
    times = times[keep]
    # clipping at the ends may tie two frames; jitter under half a frame keeps the rest apart
    return times[np.concatenate([[True], np.diff(times) > 0])]


def sample(world: np.ndarray, start: float, times: np.ndarray) -> np.ndarray:
    """Joint positions at ``times`` interpolated from the script's ``world`` samples."""
    index = (times - start) * RATE
    low = np.clip(np.floor(index).astype(int), 0, len(world) - 1)
    high = np.clip(low + 1, 0, len(world) - 1)
    weight = (index - low)[:, None, None]
    return (1 - weight) * world[low] + weight * world[high]


def observe(
    rng: np.random.Generator,
    tracker: Tracker,
    camera: Camera,
    times: np.ndarray,
    canonical: np.ndarray,
) -> tuple[np.ndarray, tuple[str, ...]]:
    """What the tracker reports for exact positions ``canonical`` ``(T, 11, 3)`` at ``times``:
    positions and joint names."""
    n = len(times)
    white = rng.normal(size=(n, len(JOINTS), 3))
    slow = ornstein_uhlenbeck(rng, n, 1.0, tracker.slow_tau, 1.0 / tracker.rate, len(JOINTS) * 3)
    wander = ornstein_uhlenbeck(rng, n, 1.0, rng.uniform(0.5, 2.0), 1.0 / tracker.rate)
    start, end = float(times[0]), float(times[-1])
    lost = _intervals(rng, tracker.lost_per_minute, (0.2, 1.5), start, end)
    occlusions = [
        (j, _intervals(rng, tracker.occlusions_per_minute, (0.05, 0.5), start, end)) for j in _LIMBS
    ]
    wrist_follows = rng.random(2) < 0.7
    outliers = _intervals(rng, tracker.outliers_per_minute, (0.0, 0.0), start, end)
    outlier_joints = rng.choice(_LIMBS, size=len(outliers))
    outlier_jumps = rng.normal(size=(len(outliers), 3))
    outlier_sizes = rng.uniform(0.05, 0.30, size=len(outliers))
    outlier_frames = rng.integers(1, 5, size=len(outliers))

    sigma = np.full(len(JOINTS), tracker.noise_trunk)
    sigma[list(_LIMBS)] = tracker.noise_limbs
    axis_factor = np.array([1.0, 1.0, tracker.depth_factor])
    slow_sigma = np.full(len(JOINTS), tracker.slow_limbs / 3.0)
    slow_sigma[list(_LIMBS)] = tracker.slow_limbs
    noisy = canonical + white * sigma[None, :, None] * axis_factor
    noisy += slow.reshape(n, len(JOINTS), 3) * slow_sigma[None, :, None] * axis_factor
    noisy[..., 2] += wander * tracker.depth_wander
    for (at, _), joint, jump, size, frames in zip(
        outliers, outlier_joints, outlier_jumps, outlier_sizes, outlier_frames, strict=True
    ):
        first = int(np.searchsorted(times, at))
        noisy[first : first + frames, joint] += jump / np.linalg.norm(jump) * size

    missing = ~camera.in_view(canonical)
    for a, b in lost:
        missing[(times >= a) & (times < b)] = True
    for joint, spans in occlusions:
        for a, b in spans:
            inside = (times >= a) & (times < b)
            missing[inside, joint] = True
            name = JOINTS[joint]
            if name.startswith("hand") and wrist_follows[0 if name.endswith("left") else 1]:
                missing[inside, JOINTS.index(name.replace("hand", "wrist"))] = True
    noisy = _smooth(noisy, missing, tracker.alpha) * tracker.scale
    noisy[missing] = np.nan

    sent = JOINT_SETS[tracker.joint_set]
    if tracker.omit_missing:
        return noisy[:, [JOINTS.index(j) for j in sent]], sent
    noisy[:, [i for i, j in enumerate(JOINTS) if j not in sent]] = np.nan
    return noisy, JOINTS


def _smooth(positions: np.ndarray, missing: np.ndarray, alpha: float) -> np.ndarray:
    """Exponential smoothing per joint, restarting after every frame the joint was lost."""
    if alpha >= 1.0:
        return positions
    out = positions.copy()
    for i in range(1, len(out)):
        carry = ~missing[i - 1] & ~missing[i]
        out[i, carry] = alpha * positions[i, carry] + (1 - alpha) * out[i - 1, carry]
    return out
