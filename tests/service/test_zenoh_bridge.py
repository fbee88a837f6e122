"""Joints in over a real Zenoh session on loopback, decisions out, current behaviour queried."""

import json
import threading

import numpy as np
import pytest

zenoh = pytest.importorskip("zenoh")

from contract import keys  # noqa: E402
from contract.fitted import shipped_rejection  # noqa: E402
from contract.payload import encode_frame  # noqa: E402
from contract.session import make_config  # noqa: E402
from recogniser.model import BehaviourModel  # noqa: E402
from recogniser.pipeline import fit_library  # noqa: E402
from recogniser.synthetic_flights import synthetic_behaviours  # noqa: E402
from service.hub import StreamHub  # noqa: E402
from service.testing import loopback_endpoint, poll_until  # noqa: E402
from service.zenoh_bridge import ZenohBridge  # noqa: E402
from tracker.publish import wait_for_subscriber  # noqa: E402
from tracker.scripted_mime import scripted_session  # noqa: E402


@pytest.fixture(scope="module")
def model():
    pipeline, config = fit_library(synthetic_behaviours(60, random_state=0))
    return BehaviourModel.from_pipeline(pipeline).with_rejection(shipped_rejection()), config


def test_published_joints_become_published_and_queryable_behaviours(model):
    endpoint = loopback_endpoint()
    hub = StreamHub(*model)
    stops = []
    received: list[dict] = []
    lock = threading.Lock()

    def on_behaviour(sample):
        with lock:
            received.append(json.loads(sample.payload.to_bytes()))

    with ZenohBridge(hub, make_config(listen=[endpoint]), on_stop=stops.append):
        with zenoh.open(make_config(connect=[endpoint])) as tracker:
            subscriber = tracker.declare_subscriber(keys.behaviour("alice"), on_behaviour)
            track, _ = scripted_session(("take_off",), random_state=2)
            block = zenoh.CongestionControl.BLOCK  # a test must not lose frames to its burst
            publisher = tracker.declare_publisher(keys.joints("alice"), congestion_control=block)
            assert wait_for_subscriber(publisher, 10.0)
            for seq, (t, frame) in enumerate(zip(track.times, track.positions, strict=True)):
                publisher.put(encode_frame(t, frame, seq))
            # Bad input on the same stream: malformed JSON, NaN joints, a bad user key.
            publisher.put(b"{not json")
            tracker.put("pantomime/bad user/joints", b"{}", congestion_control=block)
            publisher.put(encode_frame(track.times[-1] + 1, np.full((11, 3), np.nan)))
            assert poll_until(lambda: hub.metrics.frames_in == track.n_frames + 3)
            assert poll_until(lambda: any(m["behaviour"] == "take_off" for m in received))
            tracker.put(keys.STOP, b"")
            replies = list(tracker.get(keys.ALL_BEHAVIOURS, timeout=5.0))
            subscriber.undeclare()
            publisher.undeclare()
    # Exactly the two broken ones are dropped (the NaN frame is valid: nobody tracked).
    assert hub.metrics.frames_dropped == 2
    assert hub.metrics.dropped_by_kind == {"payload": 1, "key": 1}
    with lock:
        message = next(m for m in received if m["behaviour"] == "take_off")
    assert message["user"] == "alice" and message["confidence"] >= 0.6
    assert set(message["probabilities"]) >= {"take_off", "no_gesture"}
    answers = [json.loads(r.ok.payload.to_bytes()) for r in replies if r.ok is not None]
    assert [a["user"] for a in answers] == ["alice"]
    assert poll_until(lambda: len(stops) == 1, 5.0)


def test_oversized_and_hostile_payloads_are_counted_and_the_stream_goes_on(model):
    """Over real Zenoh: a 5 MB payload is dropped by its size (never parsed: counted
    "oversize", not "payload"), 400-digit numbers and deep nesting are malformed frames,
    none of them reaches last_error whole, and the good frames around them all count."""
    endpoint = loopback_endpoint()
    hub = StreamHub(*model)
    block = zenoh.CongestionControl.BLOCK
    with ZenohBridge(hub, make_config(listen=[endpoint])) as bridge:
        with zenoh.open(make_config(connect=[endpoint])) as tracker:
            publisher = tracker.declare_publisher(keys.joints("alice"), congestion_control=block)
            assert wait_for_subscriber(publisher, 10.0)
            track, _ = scripted_session(("hover",), random_state=0)
            hostile = [
                b"x" * 5_000_000,
                b'{"v": 1, "t": ' + b"9" * 400 + b', "joints": {}}',
                b'{"v": 1, "t": 0, "joints": {}, "x": ' + b"[" * 5000 + b"]" * 5000 + b"}",
            ]
            for seq, (t, frame) in enumerate(zip(track.times, track.positions, strict=True)):
                publisher.put(encode_frame(t, frame, seq))
                if seq % 50 == 10:
                    publisher.put(hostile[(seq // 50) % 3])
            expected = track.n_frames + len(range(10, track.n_frames, 50))
            assert poll_until(lambda: hub.metrics.frames_in == expected, 20.0), hub.metrics
            publisher.undeclare()
        assert bridge.callback_errors == 0
    m = hub.metrics
    assert m.frames_accepted == track.n_frames and m.frames_rejected == 0
    assert m.dropped_by_kind["oversize"] >= 1 and m.dropped_by_kind["payload"] >= 2
    assert sum(m.dropped_by_kind.values()) == m.frames_dropped == expected - track.n_frames
    assert len(m.last_error) < 300 and "xxxxxxxxxx" not in m.last_error
    assert hub.current("alice") is not None
