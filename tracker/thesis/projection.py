"""Pinhole projection, reprojection with depth, and randomised virtual cameras.

Model
-----
A camera with intrinsics ``K`` and extrinsics ``R, t`` (world to OpenCV camera frame: x
right, y down, z forward) has the projection matrix ``P = K [R | t]``. A world point ``X``
is seen at pixel ``(u, v)`` with depth ``z`` (its camera-frame z)::

    [u z, v z, z]^T = P [X; 1] = K (R X + t)

and, knowing the depth, the thesis's reprojection inverts it (method.md section 4)::

    X = P[:, :3]^-1 ([u z, v z, z]^T - P[:, 3])

With ``R = I, t = 0`` the "world" is the camera frame itself, which is what the pose
estimator reports (:mod:`tracker.body`: camera at the origin).

Virtual cameras (training priors, the benchmark)
------------------------------------------------
The world is a *person frame*: y up, the person at the origin facing +z, x to their left
(the canonical frame of a camera straight in front of them). :class:`CameraSampler` places
a camera at a random distance, height and azimuth around the person, aims it at the torso
and then turns it by a random yaw, pitch and roll, so that the person appears anywhere in
the picture, at any scale in range, seen from a little to either side.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_WORLD_UP = np.array([0.0, 1.0, 0.0])


def projection_matrix(K: np.ndarray, R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``P = K [R | t]`` (3x4)."""
    return np.asarray(K, float) @ np.hstack([np.asarray(R, float), np.reshape(t, (3, 1))])


def project(points: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pixels ``(..., 2)`` and depths ``(...)`` of world points ``(..., 3)`` under ``P``."""
    points = np.asarray(points, float)
    # [u z, v z, z] = P [X; 1]
    homogeneous = points @ P[:, :3].T + P[:, 3]
    depth = homogeneous[..., 2]
    return homogeneous[..., :2] / depth[..., None], depth


def project_many(
    points: np.ndarray, K: np.ndarray, R: np.ndarray, t: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Project ``n`` point sets ``(n, J, 3)``, each through its own camera ``R (n, 3, 3)``,
    ``t (n, 3)`` sharing ``K``: pixels ``(n, J, 2)`` and depths ``(n, J)``."""
    camera = np.einsum("nij,nkj->nki", R, points) + t[:, None, :]  # R X + t
    depth = camera[..., 2]
    pixels = camera[..., :2] / depth[..., None] * np.array([K[0, 0], K[1, 1]])
    return pixels + np.array([K[0, 2], K[1, 2]]), depth


def reproject(pixels: np.ndarray, depth: np.ndarray, P: np.ndarray) -> np.ndarray:
    """World points ``(..., 3)`` from pixels ``(..., 2)`` and depths ``(...)``.

    ``X = P[:, :3]^-1 ([u z, v z, z] - P[:, 3])``, the inverse of :func:`project`.
    """
    pixels = np.asarray(pixels, float)
    depth = np.asarray(depth, float)[..., None]
    scaled = np.concatenate([pixels * depth, depth], axis=-1)
    return np.linalg.solve(P[:, :3], (scaled - P[:, 3]).reshape(-1, 3).T).T.reshape(scaled.shape)


def look_at(position: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Extrinsics ``R, t`` of a level camera at ``position`` looking at ``target``.

    World y is up; the camera's x axis stays horizontal (no roll).
    """
    position = np.asarray(position, float)
    forward = np.asarray(target, float) - position
    forward /= np.linalg.norm(forward)
    right = np.cross(forward, _WORLD_UP)
    right /= np.linalg.norm(right)
    down = np.cross(forward, right)
    R = np.stack([right, down, forward])  # rows: camera axes in world coordinates
    return R, -R @ position


def camera_rotation(yaw: float, pitch: float, roll: float) -> np.ndarray:
    """A rotation of the camera about its own axes (radians): yaw about y (down), pitch
    about x (right), roll about z (forward), applied in that order."""
    cy, sy = np.cos(yaw), np.sin(yaw)
    cp, sp = np.cos(pitch), np.sin(pitch)
    cr, sr = np.cos(roll), np.sin(roll)
    Ry = np.array([[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]])
    Rx = np.array([[1.0, 0.0, 0.0], [0.0, cp, -sp], [0.0, sp, cp]])
    Rz = np.array([[cr, -sr, 0.0], [sr, cr, 0.0], [0.0, 0.0, 1.0]])
    return Rz @ Rx @ Ry


@dataclass(frozen=True)
class CameraSampler:
    """Ranges of the randomised virtual cameras (uniform in each; angles in degrees).

    Defaults: a webcam or robot camera 1.5-4 m away (the Kinect's working range, where the
    whole upper body fits a 62 degree field of view), from 0.3 m below to 0.6 m above the
    person's mid-spine, up to 35 degrees to either side of their facing direction, aimed
    at them give or take 12 degrees of yaw, 8 of pitch and 6 of roll.
    """

    distance: tuple[float, float] = (1.5, 4.0)
    height: tuple[float, float] = (-0.3, 0.6)
    azimuth: float = 35.0
    yaw: float = 12.0
    pitch: float = 8.0
    roll: float = 6.0

    def sample(
        self, targets: np.ndarray, rng: np.random.Generator
    ) -> tuple[np.ndarray, np.ndarray]:
        """One camera per target point ``(n, 3)``: rotations ``(n, 3, 3)``, translations
        ``(n, 3)``. The camera is placed relative to its target (the person's torso)."""
        targets = np.atleast_2d(np.asarray(targets, float))
        n = len(targets)
        distance = rng.uniform(*self.distance, n)
        height = rng.uniform(*self.height, n)
        azimuth = np.radians(rng.uniform(-self.azimuth, self.azimuth, n))
        angles = np.radians(
            rng.uniform(-1.0, 1.0, (n, 3)) * np.array([self.yaw, self.pitch, self.roll])
        )
        rotations = np.empty((n, 3, 3))
        translations = np.empty((n, 3))
        for i in range(n):
            offset = np.array([np.sin(azimuth[i]), 0.0, np.cos(azimuth[i])]) * distance[i]
            position = targets[i] + offset + np.array([0.0, height[i], 0.0])
            R, _ = look_at(position, targets[i])
            R = camera_rotation(*angles[i]) @ R
            rotations[i] = R
            translations[i] = -R @ position
        return rotations, translations
