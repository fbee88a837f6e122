"""Replay joint tracks as a live tracker would: frames on ``pantomime/<user>/joints``.

A tracker is anything that publishes joint frames (:mod:`contract.payload`); this one reads
them from recordings (any file :func:`tracker.load.load_any` reads) or from the
scripted miming person, so a running service can be tried, or load-tested, without a
camera. The camera tracker (:mod:`tracker.track_cmd`) paces video replays with the same
:class:`FramePacer` and publishes through :func:`declare_joints_publisher` and :func:`drain`.

Timing model: frames are sent at their recorded spacing divided by ``speed`` (wall clock),
and stamped with the recorded spacing, continued from track to track, so that the
recogniser sees the gesture at its true speed, the stamps keep increasing when several
recordings or loops follow each other (the service rejects frames that go back in time),
and ``speed > 1`` replays faster without making the gestures look faster.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from typing import Protocol, TypeVar

import numpy as np

from contract import keys
from contract.payload import encode_frame
from recogniser.joints import JOINTS
from recogniser.track import JointTrack

GAP_S = 1.0  # recorded seconds between consecutive tracks (a person pausing, arms lowered)
ARMS = tuple(j for j in JOINTS if j.split("_")[0] in ("elbow", "wrist", "hand"))
"""The joints a pause between recordings leaves untracked (:func:`paced_frames`)."""
DRAIN_S = 10.0  # at most this long for the service to read the last frames (5000 queued: 2.9 s)


def require_person(track: JointTrack) -> JointTrack:
    """``track`` if it holds any canonical joint, else ValueError (e.g. a vehicle flight)."""
    if not any(track.has_joint(j) for j in JOINTS):
        raise ValueError(
            f"{track.source or 'track'} has no person's joints (it has "
            f"{', '.join(track.joint_names)}): only people are published as joint frames"
        )
    return track


def canonical_frames(track: JointTrack) -> np.ndarray:
    """The track's positions in canonical joint order ``(T, len(JOINTS), 3)``, NaN where a
    joint is missing from the recording or untracked in a frame.

    Raises ValueError for a track that has none of the canonical joints (a vehicle flight).
    """
    require_person(track)
    frames = np.full((track.n_frames, len(JOINTS), 3), np.nan)
    for i, name in enumerate(JOINTS):
        if track.has_joint(name):
            frames[:, i] = track.joint(name)
    return frames


@dataclass(frozen=True)
class PacedFrame:
    """One frame to send: its stamp (tracker clock, s), positions and sequence number;
    ``resting`` marks a frame of the pause between two recordings."""

    stamp: float
    positions: np.ndarray
    seq: int
    resting: bool = False


def paced_frames(tracks: Iterable[JointTrack], gap_s: float = GAP_S) -> Iterator[PacedFrame]:
    """The frames of ``tracks`` one after another, restamped to one increasing clock
    starting at 0, with ``gap_s`` between tracks.

    The pause is not silent: a camera tracker sends a frame for every frame it grabs, and a
    stream that falls silent for the service's ``stall_s`` (1 s) hovers the drone (the
    1.0 s pause between recordings did, 5-10 times a session). So the pause is filled at the
    track's own frame rate with the person as the last frame left them, their arms not
    tracked (:data:`ARMS`): a person lowering their arms between two mimes, whom the
    recogniser reads as no gesture and the service as alive and tracked as before.
    """
    base, seq = 0.0, 0
    tracks = list(tracks)
    for index, track in enumerate(tracks):
        frames = canonical_frames(track)
        offsets = track.times - track.times[0]
        for offset, positions in zip(offsets, frames, strict=True):
            yield PacedFrame(base + float(offset), positions, seq)
            seq += 1
        if not len(offsets) or index == len(tracks) - 1:
            continue  # nothing to pause for after the last one
        end = base + float(offsets[-1])
        period = float(np.median(np.diff(offsets))) if len(offsets) > 1 else gap_s
        resting = frames[-1].copy()
        resting[[JOINTS.index(j) for j in ARMS]] = np.nan
        for k in range(1, int(gap_s / period + 1e-9) if period > 0 else 0):
            yield PacedFrame(end + k * period, resting, seq, resting=True)
            seq += 1
        base = end + gap_s


class Stamped(Protocol):
    """Anything with a ``stamp`` (seconds): a :class:`PacedFrame`, a camera frame."""

    @property
    def stamp(self) -> float: ...


F = TypeVar("F", bound=Stamped)


class FramePacer:
    """Hand frames (anything :class:`Stamped`) to ``send`` at their stamps' pace on the wall
    clock, ``speed`` times faster (``speed = 0``: as fast as possible).

    ``clock`` and ``sleep`` are injectable so the pacing itself can be tested on real time
    without a network.
    """

    def __init__(
        self,
        send: Callable,
        speed: float = 1.0,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ):
        if not (speed >= 0 and np.isfinite(speed)):
            raise ValueError(f"speed must be a finite number >= 0, got {speed}")
        self.send, self.speed, self.clock, self.sleep = send, speed, clock, sleep
        self.sent = 0

    def run(self, frames: Iterable[F]) -> int:
        """Send every frame; return how many were sent."""
        start = self.clock()
        for frame in frames:
            if self.speed > 0:
                delay = start + frame.stamp / self.speed - self.clock()
                if delay > 0:
                    self.sleep(delay)
            self.send(frame)
            self.sent += 1
        return self.sent


def publish_tracks(
    session,
    user: str,
    tracks: Iterable[JointTrack],
    speed: float = 1.0,
    user_ned: tuple[float, float, float] | None = None,
    clock_origin: float | None = None,
    wait_for_subscriber_s: float = 0.0,
    drain_s: float = DRAIN_S,
) -> int:
    """Publish ``tracks`` on an open Zenoh ``session`` as ``user``; return frames sent.

    Stamps are ``clock_origin`` (default: this process's monotonic clock at the start) plus
    the paced stamp, so a replay started later than another one for the same user is not
    rejected as late by the service. With ``wait_for_subscriber_s``, the first frame waits
    (that long at most) until a subscriber, e.g. the service, is known: Zenoh drops frames
    put before the subscriber's declaration has reached this session.

    A replay loses no frames: the publisher blocks rather than drops when the link is
    congested, and before returning it waits (``drain_s`` at most) until the service has
    read everything sent (:func:`drain`), so closing the session right after does not
    discard frames still queued on the link.
    """
    publisher = declare_joints_publisher(session, user, wait_for_subscriber_s)
    origin = time.monotonic() if clock_origin is None else clock_origin

    def send(frame: PacedFrame) -> None:
        payload = encode_frame(origin + frame.stamp, frame.positions, frame.seq, user_ned)
        publisher.put(payload)

    try:
        sent = FramePacer(send, speed).run(paced_frames(tracks))
    finally:
        publisher.undeclare()
    drain(session, user, drain_s)
    return sent


def declare_joints_publisher(session, user: str, wait_for_subscriber_s: float = 0.0):
    """A publisher on ``pantomime/<user>/joints`` that blocks rather than drops when the link
    is congested; waits (``wait_for_subscriber_s`` at most) until a subscriber is known."""
    import zenoh  # here, so that importing the pacing model needs no Zenoh

    publisher = session.declare_publisher(
        keys.joints(user), congestion_control=zenoh.CongestionControl.BLOCK
    )
    wait_for_subscriber(publisher, wait_for_subscriber_s)
    return publisher


def wait_for_subscriber(publisher, timeout_s: float) -> bool:
    """Wait (``timeout_s`` at most) until a Zenoh ``publisher`` has a matching subscriber.

    Zenoh drops what is put before a subscriber's declaration has reached the publishing
    session; a condition to wait on, where a fixed sleep would only guess.
    """
    deadline = time.monotonic() + timeout_s
    while not publisher.matching_status.matching:
        if time.monotonic() >= deadline:
            return False
        time.sleep(0.02)
    return True


def drain(session, user: str, timeout_s: float = DRAIN_S) -> None:
    """Wait (``timeout_s`` at most) until the service has received every frame this
    session sent for ``user``.

    Zenoh delivers a session's messages of one priority in order, and a query ends when
    every queryable it reached has handled it, so a query for the user's behaviour, sent
    after the last frame, ends after the service has received every frame before it. With
    no service listening it ends at once: there is nobody to wait for.
    """
    for _ in session.get(keys.behaviour(user), timeout=timeout_s):
        pass  # the answers do not matter, only that the query has ended


__all__ = [
    "FramePacer",
    "PacedFrame",
    "Stamped",
    "canonical_frames",
    "declare_joints_publisher",
    "drain",
    "paced_frames",
    "publish_tracks",
    "require_person",
    "wait_for_subscriber",
]
