"""Where the camera is and where the person stands.

World frame: metres, origin on the floor below the camera, ``y`` up, ``x`` and ``z`` level
with the canonical frame's at zero pitch (``-z`` is the way the camera looks). The camera
is ``height`` above the floor, pitched by ``pitch`` (positive = looking up) and rolled by
``roll`` about its optical axis. The canonical (output) frame is the camera's own:
``p_camera = R^T (p_world - (0, height, 0))`` with ``R = Rx(pitch) Rz(roll)``.

Ranges
------
* camera height 0.6-1.9 m (a laptop on a low table to a tripod above head height);
* the person stands 1.3-3.5 m away (a webcam at arm's length to a Kinect in a lab),
  laterally within 35 % of the half-width of the view, facing the camera within
  +-30 degrees (people face the drone, not always the lens);
* pitch aims the camera at a point between the person's torso and neck joints, +-5 degrees,
  kept within -25..+20 degrees; roll -4..+4 degrees;
* horizontal half field of view 28-37 degrees, 4:3 or 16:9 image; the person steps back
  (the camera re-aiming) until 0.45 m below the torso and 0.85 m above it fit in the view
  (a raised hand and the head are seen; an arm stretched overhead may still leave the
  image); 1.2 % of people end up 3.5-4.7 m away.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .person import Person


def rotation_x(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rotation_y(angle: np.ndarray | float) -> np.ndarray:
    """Rotations about the vertical, ``(..., 3, 3)``; positive turns forward (+z) towards
    +x, i.e. a person facing the camera turns towards their own left."""
    a = np.asarray(angle, dtype=float)
    c, s = np.cos(a), np.sin(a)
    zero, one = np.zeros_like(a), np.ones_like(a)
    return np.stack(
        [np.stack([c, zero, s], -1), np.stack([zero, one, zero], -1), np.stack([-s, zero, c], -1)],
        -2,
    )


def rotation_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class Camera:
    """A camera in the world (ranges in the module docstring)."""

    height: float
    pitch: float
    roll: float
    half_fov_x: float
    half_fov_y: float

    @property
    def rotation(self) -> np.ndarray:
        """The camera's axes in the world (columns)."""
        return rotation_x(self.pitch) @ rotation_z(self.roll)

    def to_canonical(self, world: np.ndarray) -> np.ndarray:
        """World points ``(..., 3)`` in the canonical (camera) frame."""
        return (np.asarray(world) - np.array([0.0, self.height, 0.0])) @ self.rotation

    def direction_to_canonical(self, world: np.ndarray) -> np.ndarray:
        return np.asarray(world) @ self.rotation

    def in_view(self, canonical: np.ndarray) -> np.ndarray:
        """Which points ``(..., 3)`` (canonical frame) fall inside the image."""
        depth = -canonical[..., 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            inside_x = np.abs(canonical[..., 0]) <= depth * np.tan(self.half_fov_x)
            inside_y = np.abs(canonical[..., 1]) <= depth * np.tan(self.half_fov_y)
        return (depth > 0.2) & inside_x & inside_y


@dataclass(frozen=True)
class Spot:
    """Where the person stands (a floor point under their torso) and which way they face."""

    x: float
    z: float
    yaw: float

    @property
    def root(self) -> np.ndarray:
        return np.array([self.x, 0.0, self.z])


def level_origin(person: Person, root: np.ndarray) -> np.ndarray:
    """World position of the level frame's origin (the upright torso joint)."""
    return np.asarray(root) + np.array([0.0, person.hip_height + person.torso_above_hip, 0.0])


def level_to_world(person: Person, root: np.ndarray, yaw: float, points: np.ndarray) -> np.ndarray:
    """Level-frame points ``(..., 3)`` of a person standing at ``root`` facing ``yaw``."""
    return level_origin(person, root) + np.asarray(points) @ rotation_y(yaw).T


def draw_scene(rng: np.random.Generator, person: Person) -> tuple[Camera, Spot]:
    """A camera and the spot the person stands on (ranges in the module docstring)."""
    height = float(rng.uniform(0.6, 1.9))
    half_fov_x = float(np.radians(rng.uniform(28.0, 37.0)))
    aspect = 0.75 if rng.random() < 0.5 else 0.5625
    half_fov_y = float(np.arctan(np.tan(half_fov_x) * aspect))
    torso_height = person.hip_height + person.torso_above_hip
    distance = float(rng.uniform(1.3, 3.5))
    aim = torso_height + rng.uniform(0.0, 1.0) * person.neck_above_torso
    jitter = np.radians(rng.uniform(-5, 5))
    low, high = torso_height - 0.45 * person.scale, torso_height + 0.85 * person.scale
    while True:
        # aim at the body from here; step back until the body from below the torso to a
        # raised hand fits in the image (a camera high above a child must stand further off)
        pitch = float(
            np.clip(
                np.arctan2(aim - height, distance) + jitter, np.radians(-25.0), np.radians(20.0)
            )
        )
        rays = np.arctan2(np.array([low, high]) - height, distance) - pitch
        if np.all(np.abs(rays) <= 0.95 * half_fov_y) or distance > 6.0:
            break
        distance += 0.1
    lateral = float(rng.uniform(-0.35, 0.35) * distance * np.tan(half_fov_x))
    yaw = float(np.radians(rng.uniform(-30.0, 30.0)))
    camera = Camera(height, pitch, float(np.radians(rng.uniform(-4, 4))), half_fov_x, half_fov_y)
    return camera, Spot(lateral, -distance, yaw)
