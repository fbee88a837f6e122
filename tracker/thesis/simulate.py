"""Measurements from true skeletons: what an image front end would report of a recorded
person seen by a virtual camera (the benchmark's and the tests' input).

A recorded sequence is moved to the person frame (:func:`.priors.person_frame`) and seen by
one random virtual camera for the whole sequence (:class:`.projection.CameraSampler`,
aimed at the person's median mid-spine). Its head, neck and hands become pixel
measurements with Gaussian noise and drop-outs (:class:`MeasurementNoise`): gaps of a few
frames at random, and always when a hand is outside the picture (a front end cannot see
it). The true joints are returned in the canonical frame with the camera at the origin,
as a :class:`~tracker.body.BodyPose` reports them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from recogniser.joints import JOINTS
from recogniser.track import JointTrack
from tracker.body import BodyMeasurement, CameraIntrinsics, camera_to_canonical, canonical_to_camera

from .priors import person_frame
from .projection import CameraSampler, project_many

_TORSO = JOINTS.index("torso")


@dataclass(frozen=True)
class MeasurementNoise:
    """Noise and drop-outs of simulated measurements.

    Attributes
    ----------
    sigma : float
        Pixel noise standard deviation on every measured coordinate.
    hand_missing, face_missing : float
        Fraction of frames in which each hand (the face: head and neck together) is not
        measured, in gaps of ``gap`` frames (uniform lengths).
    gap : (int, int)
        Shortest and longest gap, frames.
    """

    sigma: float = 4.0
    hand_missing: float = 0.10
    face_missing: float = 0.02
    gap: tuple[int, int] = (1, 10)

    def gaps(self, n: int, fraction: float, rng: np.random.Generator) -> np.ndarray:
        """A mask ``(n,)``, True where missing: gaps started at random frames."""
        missing = np.zeros(n, dtype=bool)
        if fraction <= 0:
            return missing
        mean_gap = 0.5 * (self.gap[0] + self.gap[1])
        # a gap starts at a frame with probability p; p * mean_gap / (1 + p * mean_gap)
        # of the frames are then missing (ignoring overlaps), solved for p
        p = fraction / (mean_gap * (1.0 - fraction))
        for start in np.flatnonzero(rng.random(n) < p):
            missing[start : start + rng.integers(self.gap[0], self.gap[1] + 1)] = True
        return missing


@dataclass(frozen=True)
class ViewedSequence:
    """A recorded sequence seen by a virtual camera."""

    times: np.ndarray  # (T,)
    joints: np.ndarray  # (T, len(JOINTS), 3): canonical frame, camera at the origin
    pixels: np.ndarray  # (T, len(JOINTS), 2): true pixels
    complete: np.ndarray  # (T,) bool: every joint of the frame recorded


def view_sequence(
    track: JointTrack,
    intrinsics: CameraIntrinsics,
    cameras: CameraSampler,
    rng: np.random.Generator,
    *,
    attempts: int = 100,
) -> ViewedSequence:
    """See ``track`` (canonical joints) by one random camera that keeps the face in view.

    Cameras are drawn until the head and neck stay in the picture in at least 95 % of the
    recorded frames (at most ``attempts`` draws, then the best one is used).
    """
    positions = person_frame(track.positions)
    centre = np.nanmedian(positions[:, _TORSO], axis=0)
    best = None
    for _ in range(attempts):
        R, t = cameras.sample(centre[None], rng)
        R, t = np.repeat(R, len(positions), 0), np.repeat(t, len(positions), 0)
        pixels, _ = project_many(positions, intrinsics.matrix, R, t)
        face = pixels[:, [JOINTS.index("head"), JOINTS.index("neck")]]
        inside = _inside(face, intrinsics).all(axis=1)
        score = float(np.nanmean(inside))
        if best is None or score > best[0]:
            camera_frame = np.einsum("nij,nkj->nki", R, positions) + t[:, None]
            best = (score, camera_frame, pixels)
        if score >= 0.95:
            break
    assert best is not None
    _, camera_frame, pixels = best
    complete = np.isfinite(positions).all(axis=(1, 2))
    return ViewedSequence(track.times, camera_to_canonical(camera_frame), pixels, complete)


def recorded_view(track: JointTrack, intrinsics: CameraIntrinsics) -> ViewedSequence:
    """See ``track`` from where it was recorded: its canonical frame is the sensor's (the
    camera at the origin), as the Kinect's own colour camera saw the person."""
    positions = np.asarray(track.positions, float)
    camera_frame = canonical_to_camera(positions)
    with np.errstate(invalid="ignore", divide="ignore"):
        pixels = camera_frame[..., :2] / camera_frame[..., 2:]
    pixels = pixels * np.array([intrinsics.fx, intrinsics.fy]) + np.array(
        [intrinsics.cx, intrinsics.cy]
    )
    complete = np.isfinite(positions).all(axis=(1, 2))
    return ViewedSequence(np.asarray(track.times, float), positions, pixels, complete)


def simulate_measurements(
    viewed: ViewedSequence,
    intrinsics: CameraIntrinsics,
    noise: MeasurementNoise,
    rng: np.random.Generator,
) -> list[BodyMeasurement]:
    """One :class:`~tracker.body.BodyMeasurement` per frame of ``viewed``.

    A point is missing in its drop-out gaps, outside the picture, or where the recording
    lost the joint. No face height is given (the thesis's measurement is pixels only).
    """
    n = len(viewed.times)
    measured = {}
    face_gap = noise.gaps(n, noise.face_missing, rng)
    for name in ("head", "neck", "hand_left", "hand_right"):
        true = viewed.pixels[:, JOINTS.index(name)]
        noisy = true + noise.sigma * rng.standard_normal(true.shape)
        gap = face_gap if name in ("head", "neck") else noise.gaps(n, noise.hand_missing, rng)
        missing = gap | ~_inside(true, intrinsics) | ~np.isfinite(true).all(axis=1)
        noisy[missing] = np.nan
        measured[name] = noisy
    return [
        BodyMeasurement(
            float(viewed.times[i]),
            head=measured["head"][i],
            neck=measured["neck"][i],
            hand_left=measured["hand_left"][i],
            hand_right=measured["hand_right"][i],
        )
        for i in range(n)
    ]


def _inside(pixels: np.ndarray, intrinsics: CameraIntrinsics) -> np.ndarray:
    u, v = pixels[..., 0], pixels[..., 1]
    with np.errstate(invalid="ignore"):
        return (u >= 0) & (u <= intrinsics.width - 1) & (v >= 0) & (v <= intrinsics.height - 1)
