"""The joint-frame payload trackers publish, version 1: UTF-8 JSON, read by a strict model.

JSON rather than a compact binary because a frame is small (11 joints, ~600 bytes), trackers
will be written in several languages, and a person debugging a stream can read it with
``z_sub``; at 30 frames/s per user the bandwidth (~18 kB/s) and parse cost (~10 us) are
negligible next to the recogniser. ``v`` makes a later binary version possible.

.. code-block:: json

    {"v": 1, "t": 12.033, "seq": 361,
     "joints": {"hand_right": [-0.15, 0.25, -2.2], "torso": [0.0, -0.1, -2.5], "head": null}}

* ``v``: the integer 1 (not ``true``, not ``1.0``).
* ``t``: seconds on the tracker's clock (monotonic per user), finite, within ±1e12;
  ``seq``: optional frame counter, an integer from 0 to 2^63 - 1.
* ``joints``: canonical joint names (:mod:`recogniser.joints`) to ``[x, y, z]`` metres in
  the canonical frame, each within ±:data:`MAX_COORDINATE_M`, or ``null`` when the joint is
  not tracked. Joints left out are not tracked either. A ``NaN`` coordinate (not JSON, but
  what Python's ``json`` writes for a lost joint) means untracked too: the one place a
  non-finite number is accepted, because it can only ever hide a joint.
* ``user_ned`` (optional): where the person stands, ``[north, east, down]`` metres from the
  field origin (the service's fixed reference: by default where the vehicle stood when the
  service first heard it, not its home, which moves at every arming), for trackers that
  know their camera's pose in that frame (a surveyed camera, a GNSS tag). A summon flies
  towards it instead of the configured position. Left out or ``null``: unknown. It must be
  three finite numbers within ±10 km: a bad one is an error, not a guess.
* Nothing else: an unknown field is an error (a new field needs a new ``v``).

The model is pydantic in strict mode (:class:`FrameV1`): its JSON parser is bounded (nesting
deeper than ~200 levels, numbers beyond float or int64 range are parse errors, not
``RecursionError`` or ``OverflowError``), and a payload over :data:`MAX_FRAME_BYTES` is
refused before it is parsed. :func:`decode_frame` raises :class:`PayloadError` for anything
wrong, with a short message that never quotes more than a few characters of the payload
(it ends up in logs and ``/metrics``).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, ValidationError, field_validator

from recogniser.joints import JOINTS
from recogniser.types import Decision

VERSION = 1
MAX_FRAME_BYTES = 16 * 1024
"""Largest joint-frame payload accepted (a frame of 11 joints is ~0.8 kB)."""
MAX_TIME_S = 1e12
MAX_COORDINATE_M = 100.0
"""Largest joint coordinate (metres from the camera) a frame may carry."""
MAX_USER_NED_M = 10_000.0
MAX_SEQ = 2**63 - 1
_INDEX = {name: i for i, name in enumerate(JOINTS)}

JointName = Literal[JOINTS]  # type: ignore[valid-type]


def _coordinate(value: float) -> float:
    if math.isnan(value):
        return value  # untracked
    if not abs(value) <= MAX_COORDINATE_M:  # also infinity, and integers beyond any float
        raise ValueError(f"coordinate beyond ±{MAX_COORDINATE_M:g} m")
    return value


Coordinate = Annotated[float, Field(allow_inf_nan=True), AfterValidator(_coordinate)]
Position = Annotated[float, Field(ge=-MAX_USER_NED_M, le=MAX_USER_NED_M)]


class PayloadError(ValueError):
    """A joint-frame payload that cannot be used; the message says why."""


class FrameV1(BaseModel):
    """Joint frame v1 as it is on the wire (strict: no coercion, no extra fields)."""

    model_config = ConfigDict(strict=True, extra="forbid", allow_inf_nan=False, frozen=True)

    v: int
    t: float = Field(ge=-MAX_TIME_S, le=MAX_TIME_S)
    seq: int | None = Field(None, ge=0, le=MAX_SEQ)
    joints: dict[JointName, tuple[Coordinate, Coordinate, Coordinate] | None]
    user_ned: tuple[Position, Position, Position] | None = None

    @field_validator("v")
    @classmethod
    def _known_version(cls, v: int) -> int:
        if v != VERSION:
            raise ValueError(f"unsupported payload version {v} (expected {VERSION})")
        return v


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
    """Parse and check one payload; every joint not given is NaN.

    Raises
    ------
    PayloadError
        Over :data:`MAX_FRAME_BYTES`, not JSON, or not a valid frame v1 (the message says
        which field and why, quoting at most a few characters of it).
    """
    size = len(payload.encode() if isinstance(payload, str) else payload)
    if size > MAX_FRAME_BYTES:
        raise PayloadError(f"{size}-byte payload over the {MAX_FRAME_BYTES}-byte limit")
    try:
        frame = FrameV1.model_validate_json(payload)
    except ValidationError as error:
        raise PayloadError(_explain(error)) from None
    positions = np.full((len(JOINTS), 3), np.nan)
    for name, point in frame.joints.items():
        if point is not None:
            positions[_INDEX[name]] = point
    positions[~np.isfinite(positions).all(axis=1)] = np.nan  # one lost coordinate: lost joint
    return JointFrame(frame.t, positions, frame.seq, frame.user_ned)


def _short(value: Any, limit: int = 24) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _explain(error: ValidationError) -> str:
    """One line saying what is wrong with a frame, in the contract's words (no payload)."""
    first = error.errors(include_url=False, include_input=False, include_context=False)[0]
    kind, where = first["type"], first["loc"]
    if kind == "json_invalid":
        return f"not JSON: {first['msg'].removeprefix('Invalid JSON: ')}"
    if not where:
        return "payload must be a JSON object"
    field = where[0]
    if kind == "extra_forbidden":
        return f"unknown field {_short(field)}"
    if kind == "missing" and len(where) == 1:
        return f"missing field {field!r}"
    if field == "v":
        return f"unsupported payload version (expected the integer {VERSION})" + (
            f": {first['msg'].removeprefix('Value error, ')}" if kind == "value_error" else ""
        )
    if field == "t":
        return f"'t' must be a finite number of seconds within ±{MAX_TIME_S:g}"
    if field == "seq":
        return f"'seq' must be an integer from 0 to {MAX_SEQ}"
    if field == "user_ned":
        return (
            "'user_ned' must be [north, east, down] finite numbers within "
            f"±{MAX_USER_NED_M:g} m, or null"
        )
    if len(where) == 1:
        return "'joints' must be an object of joint name -> [x, y, z] or null"
    joint = where[1]
    if len(where) > 2 and where[2] == "[key]":
        return f"unknown joint {_short(joint)}; known: {', '.join(JOINTS)}"
    return (
        f"joint {_short(joint)} must be [x, y, z] numbers within ±{MAX_COORDINATE_M:g} m, or null"
    )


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
