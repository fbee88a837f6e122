"""The in-memory joint track: what every recording, tracker and flight becomes.

A :class:`JointTrack` is ``T`` frames of ``J`` joints in the canonical frame
(:mod:`recogniser.joints`): ``times`` in seconds, strictly increasing, and ``positions``
``T x J x 3`` in metres. A joint that was not tracked in a frame (tracking lost, occluded,
not measured by that sensor) is ``NaN`` in all three coordinates; it is never silently zero.
Infinite values, partly-NaN points, unknown joint names and times that do not increase are
errors, reported as a :class:`RecordingError` that names the file, the frame and the
problem.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .joints import JOINTS, KNOWN_JOINTS, VEHICLE


class RecordingError(ValueError):
    """A recording that cannot be used, with where and what is wrong.

    Parameters
    ----------
    problem : str
        What is wrong, in words a user can act on.
    path : str, optional
        The file (or stream) the data came from.
    frame : int, optional
        The zero-based frame (row) where the problem is.
    """

    def __init__(self, problem: str, path: str | None = None, frame: int | None = None):
        self.problem = problem
        self.path = path
        self.frame = frame
        where = []
        if path is not None:
            where.append(str(path))
        if frame is not None:
            where.append(f"frame {frame}")
        super().__init__(": ".join([*where, problem]))


@dataclass(frozen=True, eq=False)
class JointTrack:
    """A timed sequence of 3D joint positions in the canonical frame.

    Parameters
    ----------
    times : array of shape (T,)
        Seconds, strictly increasing (any origin).
    positions : array of shape (T, J, 3)
        Metres, canonical frame. ``NaN`` (all three coordinates) marks a joint not tracked
        in that frame.
    joint_names : tuple of str
        ``J`` distinct names from :data:`recogniser.joints.JOINTS` or ``"vehicle"``.
    label : str, optional
        The behaviour or gesture class, when known.
    subject : str, optional
        Who performed it (a person, or a vehicle id).
    source : str, optional
        Where it came from (a file path, a dataset name, ``"sim"``...).
    """

    times: np.ndarray
    positions: np.ndarray
    joint_names: tuple[str, ...]
    label: str | None = None
    subject: str | None = None
    source: str | None = None
    _index: dict[str, int] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        times = np.array(self.times, dtype=float)
        positions = np.array(self.positions, dtype=float)
        names = tuple(str(n) for n in self.joint_names)
        validate_track(times, positions, names, path=self.source)
        times.setflags(write=False)
        positions.setflags(write=False)
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "positions", positions)
        object.__setattr__(self, "joint_names", names)
        object.__setattr__(self, "_index", {n: i for i, n in enumerate(names)})

    @property
    def n_frames(self) -> int:
        return int(self.times.shape[0])

    @property
    def duration(self) -> float:
        """Seconds from the first frame to the last."""
        return float(self.times[-1] - self.times[0]) if self.n_frames else 0.0

    @property
    def frame_rate(self) -> float:
        """Median frames per second (robust to dropped frames)."""
        if self.n_frames < 2:
            return float("nan")
        return float(1.0 / np.median(np.diff(self.times)))

    def joint(self, name: str) -> np.ndarray:
        """Positions ``(T, 3)`` of one joint (``NaN`` rows where it was not tracked)."""
        try:
            return self.positions[:, self._index[name], :]
        except KeyError:
            raise KeyError(
                f"joint {name!r} is not in this track (it has {', '.join(self.joint_names)})"
            ) from None

    def has_joint(self, name: str) -> bool:
        return name in self._index

    def tracked(self) -> np.ndarray:
        """Boolean mask ``(T, J)``: True where the joint was tracked."""
        return ~np.isnan(self.positions[..., 0])

    def between(self, start: float, end: float) -> JointTrack:
        """The frames with ``start <= t <= end`` (same metadata)."""
        keep = (self.times >= start) & (self.times <= end)
        return self.with_frames(keep)

    def with_frames(self, keep: np.ndarray) -> JointTrack:
        """A track with only the frames selected by a boolean mask or index array."""
        return JointTrack(
            self.times[keep],
            self.positions[keep],
            self.joint_names,
            label=self.label,
            subject=self.subject,
            source=self.source,
        )

    def relabelled(self, label: str | None) -> JointTrack:
        return JointTrack(
            self.times,
            self.positions,
            self.joint_names,
            label=label,
            subject=self.subject,
            source=self.source,
        )

    def equals(self, other: JointTrack) -> bool:
        """Exact equality of data (NaN equal to NaN) and metadata."""
        return (
            self.joint_names == other.joint_names
            and (self.label, self.subject, self.source)
            == (other.label, other.subject, other.source)
            and np.array_equal(self.times, other.times)
            and np.array_equal(self.positions, other.positions, equal_nan=True)
        )


def validate_track(
    times: np.ndarray,
    positions: np.ndarray,
    joint_names: tuple[str, ...],
    path: str | None = None,
) -> None:
    """Check the invariants of a :class:`JointTrack`; raise :class:`RecordingError` if broken."""
    if times.ndim != 1:
        raise RecordingError(f"times must be a vector, got shape {times.shape}", path)
    if times.shape[0] == 0:
        raise RecordingError("the recording has no frames", path)
    if positions.ndim != 3 or positions.shape[2] != 3:
        raise RecordingError(
            f"positions must have shape (frames, joints, 3), got {positions.shape}", path
        )
    if positions.shape[0] != times.shape[0]:
        raise RecordingError(
            f"{times.shape[0]} timestamps but {positions.shape[0]} frames of positions", path
        )
    if positions.shape[1] != len(joint_names):
        raise RecordingError(
            f"{len(joint_names)} joint names but {positions.shape[1]} joints of positions", path
        )
    unknown = [n for n in joint_names if n not in KNOWN_JOINTS]
    if unknown:
        raise RecordingError(
            f"unknown joint(s) {', '.join(map(repr, unknown))}; "
            f"known: {', '.join((*JOINTS, VEHICLE))}",
            path,
        )
    if len(set(joint_names)) != len(joint_names):
        raise RecordingError(f"joint names repeat: {joint_names}", path)
    bad_time = ~np.isfinite(times)
    if bad_time.any():
        raise RecordingError("timestamp is not finite", path, int(np.argmax(bad_time)))
    steps = np.diff(times)
    if (steps <= 0).any():
        frame = int(np.argmax(steps <= 0)) + 1
        raise RecordingError(
            f"timestamps must increase: {times[frame - 1]!r} then {times[frame]!r}", path, frame
        )
    if np.isinf(positions).any():
        frame = int(np.argmax(np.isinf(positions).any(axis=(1, 2))))
        raise RecordingError("position is infinite", path, frame)
    nan = np.isnan(positions)
    partial = nan.any(axis=2) & ~nan.all(axis=2)
    if partial.any():
        frame = int(np.argmax(partial.any(axis=1)))
        joint = joint_names[int(np.argmax(partial[frame]))]
        raise RecordingError(
            f"joint {joint!r} has some but not all coordinates missing (NaN)", path, frame
        )
