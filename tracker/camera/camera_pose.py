"""Where the camera is in the field frame, and so where the tracked person stands.

The field frame is the service's fixed reference (north, east, down metres from the field
origin: by default where the vehicle stood when the service first heard it; not its home,
which PX4 moves at every arming).

Model: the camera's optical centre is at ``(north, east, down)`` metres from the field
origin (NED); its optical axis points at heading ``yaw`` (degrees clockwise from north)
and elevation ``pitch`` (degrees, positive looking up); the camera is not rolled (its
image rows are level). In NED, the camera's axes (OpenCV: x right, y down, z forward) are::

    forward z = ( cos(pitch) cos(yaw), cos(pitch) sin(yaw), -sin(pitch) )
    right   x = ( -sin(yaw),           cos(yaw),             0          )
    down    y = z × x

and a point ``p_cam`` is at ``C + [x y z] p_cam`` in NED. A pose's joints are canonical
(x right, y up, z towards the camera, camera at the origin: :mod:`tracker.body`), turned
into the camera frame first.

The person's position (``user_ned`` of :mod:`contract.payload`) is the torso's (else the
neck's) north and east, with ``down`` the ground's (``ground_down``, default 0: home is on
the ground): a summon flies to where the person stands, not to their chest.

Given as ``--camera-pose N,E,D,YAW,PITCH`` or a TOML file with a ``[camera]`` table (or
top-level keys) ``north``, ``east``, ``down``, ``yaw``, ``pitch`` and optionally
``ground_down``.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from recogniser.joints import JOINTS

from ..body import BodyPose, canonical_to_camera

_TORSO, _NECK = JOINTS.index("torso"), JOINTS.index("neck")
_FIELDS = ("north", "east", "down", "yaw", "pitch")


@dataclass(frozen=True)
class CameraPose:
    """The camera's position (m, field NED) and orientation (degrees) with the ground's down."""

    north: float
    east: float
    down: float
    yaw: float = 0.0
    pitch: float = 0.0
    ground_down: float = 0.0

    def __post_init__(self) -> None:
        values = (self.north, self.east, self.down, self.yaw, self.pitch, self.ground_down)
        if not all(isinstance(v, int | float) and math.isfinite(v) for v in values):
            raise ValueError(f"camera pose values must be finite numbers, got {values}")
        if not -90.0 <= self.pitch <= 90.0:
            raise ValueError(f"camera pitch must be within -90..90 degrees, got {self.pitch}")

    @property
    def rotation(self) -> np.ndarray:
        """``R`` (3x3): columns are the camera's x (right), y (down), z (forward) in NED."""
        yaw, pitch = math.radians(self.yaw), math.radians(self.pitch)
        forward = np.array(
            [math.cos(pitch) * math.cos(yaw), math.cos(pitch) * math.sin(yaw), -math.sin(pitch)]
        )
        right = np.array([-math.sin(yaw), math.cos(yaw), 0.0])
        down = np.cross(forward, right)
        return np.column_stack([right, down, forward])

    @property
    def position(self) -> np.ndarray:
        return np.array([self.north, self.east, self.down], float)

    def camera_to_ned(self, points: np.ndarray) -> np.ndarray:
        """Points ``(..., 3)`` in the OpenCV camera frame to field-frame NED."""
        return np.asarray(points, float) @ self.rotation.T + self.position

    def ned_to_camera(self, points: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`camera_to_ned`."""
        return (np.asarray(points, float) - self.position) @ self.rotation

    def canonical_to_ned(self, points: np.ndarray) -> np.ndarray:
        """Joint positions ``(..., 3)`` in the canonical frame (camera at origin) to NED."""
        return self.camera_to_ned(canonical_to_camera(points))

    def user_ned(self, pose: BodyPose) -> tuple[float, float, float] | None:
        """Where the person stands: the torso's (else the neck's) north, east; ground down.

        None when neither is estimated (nobody tracked): the frame then says nothing about
        the position rather than something invented.
        """
        for index in (_TORSO, _NECK):
            point = pose.joints[index]
            if np.isfinite(point).all():
                north, east, _ = self.canonical_to_ned(point)
                return float(north), float(east), float(self.ground_down)
        return None

    @classmethod
    def parse(cls, text: str) -> CameraPose:
        """``"N,E,D,YAW,PITCH"`` (metres, degrees) or the path of a TOML file."""
        path = Path(text)
        if path.suffix.lower() == ".toml" or path.is_file():
            return cls.from_toml(path)
        try:
            values = [float(x) for x in text.split(",")]
        except ValueError:
            values = []
        if len(values) != 5:
            raise ValueError(
                f"camera pose must be NORTH,EAST,DOWN,YAW,PITCH (m, m, m, deg, deg) or a "
                f".toml file, got {text!r}"
            )
        return cls(*values)

    @classmethod
    def from_toml(cls, path: str | Path) -> CameraPose:
        """Read ``north, east, down, yaw, pitch[, ground_down]`` from a TOML file."""
        path = Path(path)
        try:
            document = tomllib.loads(path.read_text())
        except (OSError, tomllib.TOMLDecodeError) as error:
            raise ValueError(f"cannot read the camera pose {path}: {error}") from None
        table = document.get("camera", document)
        missing = [k for k in _FIELDS if k not in table]
        if missing:
            raise ValueError(f"{path}: the camera pose lacks {', '.join(missing)}")
        unknown = set(table) - {*_FIELDS, "ground_down"}
        if unknown:
            raise ValueError(f"{path}: unknown camera pose keys {', '.join(sorted(unknown))}")
        try:
            values = {k: float(v) for k, v in table.items()}
        except (TypeError, ValueError):
            raise ValueError(f"{path}: camera pose values must be numbers") from None
        return cls(**values)
