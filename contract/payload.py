"""The joint-frame payload trackers publish, version 1: UTF-8 JSON.

JSON rather than a compact binary because a frame is small (11 joints, ~600 bytes), trackers
will be written in several languages, and a person debugging a stream can read it with
``z_sub``; at 30 frames/s per user the bandwidth (~18 kB/s) and parse cost (~20 us) are
negligible next to the recogniser. ``v`` makes a later binary version possible.

.. code-block:: json

    {"v": 1, "t": 12.033, "seq": 361,
     "joints": {"hand_right": [-0.15, 0.25, -2.2], "torso": [0.0, -0.1, -2.5], "head": null}}

* ``t``: seconds on the tracker's clock (monotonic per user); ``seq``: optional frame counter.
* ``joints``: canonical joint names (:mod:`recogniser.joints`) to ``[x, y, z]`` metres in
  the canonical frame, or ``null`` when the joint is not tracked. Joints left out are not
  tracked either. Non-finite numbers are treated as untracked.
* ``user_ned`` (optional): where the person stands, ``[north, east, down]`` metres from the
  field origin (the service's fixed reference: by default where the vehicle stood when the
  service first heard it, not its home, which moves at every arming), for trackers that
  know their camera's pose in that frame (a surveyed camera, a GNSS tag). A summon flies
  towards it instead of the configured position. Left out or ``null``: unknown. It must be
  three finite numbers: a bad one is an error, not a guess.

:func:`decode_frame` raises :class:`PayloadError` (with the reason) for anything else.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

import numpy as np

from recogniser.joints import JOINTS
from recogniser.types import Decision

VERSION = 1
_INDEX = {name: i for i, name in enumerate(JOINTS)}


class PayloadError(ValueError):
    """A joint-frame payload that cannot be used; the message says why."""


@dataclass(frozen=True)
class JointFrame:
    time: float
    positions: np.ndarray  # (len(JOINTS), 3), NaN where untracked
    seq: int | None = None
    user_ned: tuple[float, float, float] | None = None


def encode_frame(
    time: float,
    positions: np.ndarray,
    seq: int | None = None,
    user_ned: tuple[float, float, float] | None = None,
) -> bytes:
    """Encode canonical-order positions ``(len(JOINTS), 3)`` (NaN = untracked) as JSON bytes."""
    joints = {
        name: (None if np.isnan(p).any() else [float(v) for v in p])
        for name, p in zip(JOINTS, np.asarray(positions, float), strict=True)
    }
    message: dict = {"v": VERSION, "t": float(time), "joints": joints}
    if seq is not None:
        message["seq"] = int(seq)
    if user_ned is not None:
        message["user_ned"] = [float(c) for c in user_ned]
    return json.dumps(message, separators=(",", ":")).encode()


def decode_frame(payload: bytes | str) -> JointFrame:
    """Parse and check one payload; every joint not given is NaN."""
    try:
        message = json.loads(payload)
    except (ValueError, UnicodeDecodeError) as error:
        raise PayloadError(f"not JSON: {error}") from None
    if not isinstance(message, dict):
        raise PayloadError("payload must be a JSON object")
    if message.get("v") != VERSION:
        raise PayloadError(f"unsupported payload version {message.get('v')!r} (expected {VERSION})")
    time = message.get("t")
    if isinstance(time, bool) or not isinstance(time, int | float) or not math.isfinite(time):
        raise PayloadError(f"'t' must be a finite number of seconds, got {time!r}")
    seq = message.get("seq")
    if seq is not None and (isinstance(seq, bool) or not isinstance(seq, int)):
        raise PayloadError(f"'seq' must be an integer, got {seq!r}")
    joints = message.get("joints")
    if not isinstance(joints, dict):
        raise PayloadError("'joints' must be an object of joint name -> [x, y, z] or null")
    positions = np.full((len(JOINTS), 3), np.nan)
    for name, point in joints.items():
        if name not in _INDEX:
            raise PayloadError(f"unknown joint {name!r}; known: {', '.join(JOINTS)}")
        if point is None:
            continue
        if (
            not isinstance(point, list)
            or len(point) != 3
            or not all(isinstance(v, int | float) and not isinstance(v, bool) for v in point)
        ):
            raise PayloadError(f"joint {name!r} must be [x, y, z] numbers or null, got {point!r}")
        positions[_INDEX[name]] = point
    positions[~np.isfinite(positions).all(axis=1)] = np.nan
    return JointFrame(float(time), positions, seq, _user_ned(message.get("user_ned")))


def _user_ned(value: object) -> tuple[float, float, float] | None:
    if value is None:
        return None
    if (
        not isinstance(value, list)
        or len(value) != 3
        or not all(
            isinstance(c, int | float) and not isinstance(c, bool) and math.isfinite(c)
            for c in value
        )
    ):
        raise PayloadError(
            f"'user_ned' must be [north, east, down] finite numbers or null, got {value!r}"
        )
    north, east, down = (float(c) for c in value)
    return (north, east, down)


def decision_to_dict(
    user: str, decision: Decision, user_ned: tuple[float, float, float] | None = None
) -> dict:
    """The JSON shape of a decision on Zenoh and REST; ``user_ned`` is the tracked position
    of the user (:meth:`StreamHub.user_position`), None when the tracker gives none."""
    return {
        "user": user,
        "behaviour": decision.behaviour,
        "confidence": decision.confidence,
        "candidate": decision.candidate,
        "probabilities": decision.probabilities,
        "window": {"start": decision.window_start, "end": decision.window_end},
        "time": decision.time,
        "changed": decision.changed,
        "joint": decision.joint,
        "reason": decision.reason,
        "user_ned": list(user_ned) if user_ned is not None else None,
    }
