"""The per-user hub: bad frames counted, never fatal; the tracked user position kept fresh."""

from __future__ import annotations

import json

import numpy as np
import pytest

from contract.payload import decision_to_dict, encode_frame
from recogniser.joints import JOINTS
from recogniser.model import BehaviourModel
from recogniser.pipeline import fit_library
from recogniser.synthetic_flights import synthetic_behaviours
from service.hub import USER_POSITION_MAX_AGE_S, StreamHub
from tracker.scripted_mime import scripted_session


@pytest.fixture(scope="module")
def model():
    pipeline, config = fit_library(synthetic_behaviours(40, random_state=0))
    return BehaviourModel.from_pipeline(pipeline), config


def still(t: float, user_ned=None) -> bytes:
    return encode_frame(t, np.zeros((len(JOINTS), 3)), user_ned=user_ned)


def test_bad_frames_are_counted_and_the_stream_goes_on(model) -> None:
    hub = StreamHub(*model)
    track, _ = scripted_session(("take_off",), random_state=1)
    decisions = []
    for i, (t, frame) in enumerate(zip(track.times, track.positions, strict=True)):
        if i == 40:
            hub.ingest("alice", b"{broken")
            hub.ingest("alice", encode_frame(t - 0.5, frame))  # late
        decisions.append(hub.ingest("alice", encode_frame(t, frame)))
        if i == 41:
            hub.ingest("alice", encode_frame(t, frame))  # duplicated
    hub.ingest("no spaces allowed", encode_frame(99.0, track.positions[0]))
    assert hub.metrics.frames_in == track.n_frames + 4
    assert hub.metrics.frames_dropped == 2  # the broken payload and the bad user id
    assert hub.rejected_frames() == 2  # the late and the duplicated frame
    assert hub.users() == ["alice"]
    made = [d for d in decisions if d is not None]
    assert made and any(d.behaviour == "take_off" for d in made)
    assert hub.current("alice") is made[-1]


def test_the_hub_refuses_users_beyond_its_limit(model) -> None:
    hub = StreamHub(*model, max_users=2)
    for user in ("a", "b", "c"):
        hub.ingest(user, still(0.0))
    assert hub.users() == ["a", "b"]
    assert "more than 2 users" in hub.metrics.last_error


def test_the_tracked_user_position_is_offered_only_while_fresh(model) -> None:
    hub = StreamHub(*model)
    hub.ingest("alice", still(0.0))
    assert hub.user_position("alice") is None and hub.user_position("bob") is None
    hub.ingest("alice", still(1.0, user_ned=(8.0, 1.0, 0.0)))
    hub.ingest("alice", still(0.5, user_ned=(-50.0, 0.0, 0.0)))  # late: never replaces newer
    assert hub.user_position("alice") == (8.0, 1.0, 0.0)
    hub.ingest("alice", still(1.0 + USER_POSITION_MAX_AGE_S))  # frames without a position
    assert hub.user_position("alice") == (8.0, 1.0, 0.0)
    hub.ingest("alice", still(1.1 + USER_POSITION_MAX_AGE_S))
    assert hub.user_position("alice") is None  # stale: the configured position applies


def test_a_decision_message_carries_the_tracked_position(model) -> None:
    hub = StreamHub(*model)
    track, _ = scripted_session(("hover",), random_state=0)
    decision = None
    for t, frame in zip(track.times, track.positions, strict=True):
        decision = hub.ingest("alice", encode_frame(t, frame, user_ned=(3.0, 4.0, 0.0))) or decision
    assert decision is not None
    message = decision_to_dict("alice", decision, hub.user_position("alice"))
    assert message["user_ned"] == [3.0, 4.0, 0.0]
    assert json.loads(json.dumps(message)) == message  # plain JSON on Zenoh and REST
    assert decision_to_dict("alice", decision)["user_ned"] is None
