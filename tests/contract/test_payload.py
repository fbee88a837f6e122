"""The joint-frame payload v1: round trip, and one clear error per kind of bad frame."""

from __future__ import annotations

import json

import numpy as np
import pytest

from contract.payload import MAX_FRAME_BYTES, PayloadError, decode_frame, encode_frame
from recogniser.joints import JOINTS


def frame_positions(seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).normal(size=(len(JOINTS), 3))


def test_a_frame_round_trips_with_untracked_joints_and_the_user_position() -> None:
    positions = frame_positions()
    positions[3] = np.nan
    frame = decode_frame(encode_frame(12.5, positions, seq=7, user_ned=(8.0, -1.5, 0.0)))
    assert frame.time == 12.5 and frame.seq == 7
    np.testing.assert_array_equal(np.isnan(frame.positions), np.isnan(positions))
    np.testing.assert_allclose(
        frame.positions[~np.isnan(positions)], positions[~np.isnan(positions)]
    )
    assert frame.user_ned == (8.0, -1.5, 0.0)
    assert "user_ned" not in json.loads(encode_frame(1.0, positions))


def test_partial_and_non_finite_joints_are_untracked_not_zero() -> None:
    message = {"v": 1, "t": 1.0, "joints": {"hand_right": [0.1, 0.2, 0.3], "head": None}}
    frame = decode_frame(json.dumps(message))
    assert np.isfinite(frame.positions).all(axis=1).sum() == 1
    assert frame.positions[JOINTS.index("hand_right")].tolist() == [0.1, 0.2, 0.3]
    assert frame.user_ned is None
    # JSON has no NaN, but Python's json emits and reads it: a NaN coordinate is untracked.
    frame = decode_frame('{"v": 1, "t": 1.0, "joints": {"torso": [NaN, 0, 0]}}')
    assert np.isnan(frame.positions).all()


@pytest.mark.parametrize(
    ("payload", "says"),
    [
        (b"{not json", "not JSON"),
        (b"\xff\xfe", "not JSON"),
        ("[1, 2]", "JSON object"),
        ('{"v": 2, "t": 0, "joints": {}}', "version 2"),
        ('{"v": 1, "t": "now", "joints": {}}', "'t' must be a finite number"),
        ('{"v": 1, "t": Infinity, "joints": {}}', "'t' must be a finite number"),
        ('{"v": 1, "t": true, "joints": {}}', "'t' must be a finite number"),
        ('{"v": 1, "t": 0, "seq": 1.5, "joints": {}}', "'seq' must be an integer"),
        ('{"v": 1, "t": 0, "joints": []}', "'joints' must be an object"),
        ('{"v": 1, "t": 0, "joints": {"tail": [0, 0, 0]}}', "unknown joint 'tail'"),
        ('{"v": 1, "t": 0, "joints": {"head": [0, 0]}}', "joint 'head' must be [x, y, z]"),
        ('{"v": 1, "t": 0, "joints": {"head": [0, "a", 0]}}', "joint 'head' must be"),
        ('{"v": 1, "t": 0, "joints": {}, "user_ned": [1, 2]}', "'user_ned' must be"),
        ('{"v": 1, "t": 0, "joints": {}, "user_ned": [1, NaN, 0]}', "'user_ned' must be"),
        ('{"v": 1, "t": 0, "joints": {}, "user_ned": [1, true, 0]}', "'user_ned' must be"),
    ],
)
def test_bad_payloads_raise_one_error_type_that_says_why(payload, says: str) -> None:
    with pytest.raises(PayloadError, match=None) as error:
        decode_frame(payload)
    assert says in str(error.value)


HUGE = "9" * 400  # a 400-digit integer: valid JSON, too big for a float or an int64


@pytest.mark.parametrize(
    ("payload", "says"),
    [
        ('{"v": 1, "t": @, "joints": {}}'.replace("@", HUGE), "'t'"),
        ('{"v": 1, "t": 0, "seq": @, "joints": {}}'.replace("@", HUGE), "'seq'"),
        ('{"v": 1, "t": 0, "joints": {"head": [@, 0, 0]}}'.replace("@", HUGE), "joint 'head'"),
        ('{"v": 1, "t": 0, "joints": {}, "user_ned": [@, 0, 0]}'.replace("@", HUGE), "'user_ned'"),
        (
            '{"v": 1, "t": 0, "joints": {}, "x": @}'.replace("@", "[" * 5000 + "]" * 5000),
            "not JSON",
        ),
        ("[" * 8000 + "]" * 8000, "not JSON"),
        ("[" * 100_000 + "]" * 100_000, "byte limit"),
        ('{"v": true, "t": 0, "joints": {}}', "version"),
        ('{"v": 1.0, "t": 0, "joints": {}}', "version"),
        ('{"v": 1, "t": 1e13, "joints": {}}', "'t'"),
        ('{"v": 1, "t": 0, "seq": -1, "joints": {}}', "'seq'"),
        ('{"v": 1, "t": 0, "joints": {"head": [1e6, 0, 0]}}', "joint 'head'"),
        ('{"v": 1, "t": 0, "joints": {}, "user_ned": [1e9, 0, 0]}', "'user_ned'"),
        ('{"v": 1, "t": 0, "joints": {}, "colour": "red"}', "unknown field 'colour'"),
    ],
)
def test_hostile_numbers_and_nesting_are_payload_errors_not_crashes(payload, says) -> None:
    """Big integers (OverflowError), deep nesting (RecursionError), booleans posing as
    numbers: every one is a PayloadError that says where, never another exception."""
    with pytest.raises(PayloadError) as error:
        decode_frame(payload)
    assert says in str(error.value)


def test_an_oversized_payload_is_refused_before_parsing_with_a_short_message() -> None:
    big = b'{"v": 1, "t": 0, "joints": {}, "pad": "' + b"x" * (MAX_FRAME_BYTES + 1) + b'"}'
    with pytest.raises(PayloadError, match=f"over the {MAX_FRAME_BYTES}-byte limit") as error:
        decode_frame(big)
    assert len(str(error.value)) < 200


def test_error_messages_never_carry_the_payload_along() -> None:
    junk = "A" * 5000
    for payload in (
        '{"v": 1, "t": 0, "joints": {"head": "@"}}'.replace("@", junk),
        '{"v": 1, "t": 0, "joints": {"@": [0, 0, 0]}}'.replace("@", junk),
        '{"v": "@", "t": 0, "joints": {}}'.replace("@", junk),
        '{"v": 1, "t": 0, "joints": {}, "user_ned": ["@"]}'.replace("@", junk),
        junk,
    ):
        with pytest.raises(PayloadError) as error:
            decode_frame(payload)
        assert len(str(error.value)) < 300, str(error.value)[:400]
