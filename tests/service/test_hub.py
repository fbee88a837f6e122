"""The per-user hub: bad frames counted, never fatal; the tracked user position kept fresh."""

from __future__ import annotations

import json
import threading

import numpy as np
import pytest

from contract.fitted import shipped_rejection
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
    return BehaviourModel.from_pipeline(pipeline).with_rejection(shipped_rejection()), config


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
    clock = Clock()
    hub = StreamHub(*model, max_users=2, clock=clock)
    stream(hub, "a", clock, 0.0, 1.0)
    stream(hub, "b", clock, 0.0, 1.0)  # two live streams (30 frames a second)
    hub.ingest("c", still(0.0))
    assert hub.users() == ["a", "b"]
    assert "no room (2 users" in hub.metrics.last_error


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


class Clock:
    """The hub's wall clock, moved by the test."""

    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


def stream(hub, user: str, clock: Clock, start: float, seconds: float, fps: float = 30.0):
    """Frames at ``fps`` on the tracker's clock from ``start``, the wall clock keeping pace."""
    track, _ = scripted_session(("hover",), random_state=0)
    decisions = []
    for i in range(int(seconds * fps)):
        clock.now += 1 / fps
        frame = track.positions[i % track.n_frames]
        decisions.append(hub.ingest(user, encode_frame(start + i / fps, frame)))
    return decisions


def counters_add_up(hub) -> bool:
    m = hub.metrics
    return m.frames_in == m.frames_accepted + m.frames_dropped + m.frames_rejected


def test_a_far_future_frame_neither_locks_the_pilot_out_nor_blinds_the_stall_failsafe(model):
    clock = Clock()
    hub = StreamHub(*model, clock=clock)
    stream(hub, "alice", clock, 0.0, 2.0)
    assert hub.ingest("alice", still(1e11)) is None  # one frame stamped 3,000 years ahead
    decisions = stream(hub, "alice", clock, 2.0, 4.0)
    assert hub.metrics.rejected_by_reason == {"ahead": 1}  # only that one
    assert hub.metrics.frames_accepted == 180 and any(decisions)
    assert hub.current("alice").time > 5.0  # the pilot's stream went on
    assert counters_add_up(hub)


def test_only_accepted_frames_count_as_signs_of_life(model):
    clock = Clock()
    hub = StreamHub(*model, clock=clock)
    stream(hub, "alice", clock, 0.0, 1.0)
    assert hub.seconds_since_frame("alice") == pytest.approx(0.0)
    for _ in range(90):  # 3 s of frames it cannot use: late, duplicated, far ahead
        clock.now += 1 / 30
        hub.ingest("alice", still(0.5))
        hub.ingest("alice", still(1e12))
    assert hub.seconds_since_frame("alice") == pytest.approx(3.0)  # stalled, as it is
    assert hub.metrics.rejected_by_reason == {"late": 90, "ahead": 90}
    assert counters_add_up(hub)


def test_a_replay_faster_than_real_time_and_its_gaps_are_accepted(model):
    """``pantomime publish --speed 0``: tracker time races ahead of the wall, one frame at a
    time; a 1 s gap between recordings; a tracker paused for a minute (wall and tracker)."""
    clock = Clock()
    hub = StreamHub(*model, clock=clock)
    for i in range(300):  # 10 s of tracker time, no wall time at all
        hub.ingest("alice", still(i / 30))
    hub.ingest("alice", still(300 / 30 + 1.0))
    clock.now += 60.0
    hub.ingest("alice", still(300 / 30 + 61.0))
    assert hub.metrics.frames_accepted == 302 and hub.metrics.frames_rejected == 0


def test_silent_users_are_forgotten_so_junk_names_cannot_keep_pilots_out(model):
    clock = Clock()
    hub = StreamHub(*model, max_users=4, user_timeout_s=10.0, clock=clock)
    for junk in ("junk0", "junk1", "junk2", "junk3"):  # published once, never again
        hub.ingest(junk, still(0.0))
    clock.now += 5.0
    hub.ingest("junk0", still(5.0))  # junk0 is still alive
    hub.ingest("alice", still(0.0))  # a newcomer displaces the weakest (junk1: one frame)
    assert hub.users() == ["alice", "junk0", "junk2", "junk3"]
    clock.now += 6.0  # junk2 and junk3 have been silent for 11 s
    hub.ingest("alice", still(6.0))
    hub.ingest("bob", still(0.0))
    assert hub.users() == ["alice", "bob", "junk0"]
    assert hub.metrics.users_evicted == 3
    clock.now += 20.0
    assert hub.evict_idle() == ["alice", "bob", "junk0"] and hub.users() == []
    assert hub.seconds_since_frame("alice") == float("inf")  # forgotten counts as stalled
    assert counters_add_up(hub)


def test_parsing_happens_outside_the_hub_lock(model, monkeypatch):
    """A frame being decoded (a slow decode stands in for a big payload) never blocks
    readers: the REST endpoints and the queryable read the hub on other threads."""
    import service.hub as hub_module

    hub = StreamHub(*model)
    hub.ingest("alice", still(0.0))
    entered, release = threading.Event(), threading.Event()
    real = hub_module.decode_frame

    def slow_decode(payload):
        entered.set()
        release.wait(10)
        return real(payload)

    monkeypatch.setattr(hub_module, "decode_frame", slow_decode)
    writer = threading.Thread(target=hub.ingest, args=("alice", still(1.0)))
    writer.start()
    assert entered.wait(5)
    read: list = []
    reader = threading.Thread(target=lambda: read.append((hub.users(), hub.current("alice"))))
    reader.start()
    reader.join(5)
    blocked = reader.is_alive()
    release.set()
    writer.join(5)
    assert not blocked and read and read[0][0] == ["alice"]


def test_a_decoder_exception_of_any_kind_is_counted_not_raised(model, monkeypatch):
    import service.hub as hub_module

    def broken(payload):
        raise RecursionError("maximum recursion depth exceeded")

    hub = StreamHub(*model)
    monkeypatch.setattr(hub_module, "decode_frame", broken)
    assert hub.ingest("alice", b"{}") is None
    assert hub.metrics.dropped_by_kind == {"payload": 1}
    assert "RecursionError" in hub.metrics.last_error and counters_add_up(hub)


# -- issue 19: a user's clock that outliers and other trackers cannot move -----------------


def mime_frames(behaviour: str, start: float, fps: float = 30.0, seconds: float = 6.0):
    """A scripted person miming ``behaviour``: (tracker time, payload) at ``fps``."""
    track, _ = scripted_session((behaviour,), random_state=3)
    n = min(track.n_frames, int(seconds * fps))
    return [(start + i / fps, encode_frame(start + i / fps, track.positions[i])) for i in range(n)]


def test_a_frame_far_in_the_past_on_a_fresh_stream_locks_nobody_out(model):
    """Finding 2a: one frame at t = -1e12 first, then one every 5 s, while alice streams."""
    clock = Clock()
    hub = StreamHub(*model, clock=clock)
    hub.ingest("alice", still(-1e12))
    rejected = 0
    for i in range(30 * 30):  # 30 s of alice at 30 frames a second
        clock.now += 1 / 30
        if i % 150 == 0:
            hub.ingest("alice", still(-1e12 + 5.0 * (i // 150 + 1)))
        before = hub.metrics.frames_rejected
        hub.ingest("alice", still(100.0 + i / 30))
        rejected += hub.metrics.frames_rejected > before
    assert rejected <= 3  # the few frames that confirm the new clock at most
    assert hub.seconds_since_frame("alice") == pytest.approx(0.0)
    assert counters_add_up(hub)


def test_frames_stamped_seconds_ahead_never_ratchet_a_live_stream(model):
    """Finding 2b: 12 frames at the stream's clock + 4.9 s over 6 s, amid the real frames."""
    clock = Clock()
    hub = StreamHub(*model, clock=clock)
    stream(hub, "alice", clock, 0.0, 1.0)
    real_rejected = 0
    for i in range(180):
        clock.now += 1 / 30
        t = 1.0 + i / 30
        if i % 15 == 0 and i < 180:
            hub.ingest("alice", still(t + 4.9))
        before = hub.metrics.frames_rejected
        hub.ingest("alice", still(t))
        real_rejected += hub.metrics.frames_rejected > before
    assert real_rejected == 0
    assert hub.metrics.rejected_by_reason.get("ahead") == 12
    assert counters_add_up(hub)


def test_a_tracker_clock_jumping_back_is_followed_within_a_few_frames(model):
    """Finding 2c: the tracker's clock steps back 100 s (a restart): was 10.2 s locked out."""
    clock = Clock()
    hub = StreamHub(*model, clock=clock)
    stream(hub, "alice", clock, 500.0, 2.0)
    stream(hub, "alice", clock, 400.0, 2.0)
    assert hub.metrics.rejected_by_reason.get("late", 0) <= 3
    assert hub.current("alice") is None or hub.current("alice").time < 500.0
    assert hub.seconds_since_frame("alice") == pytest.approx(0.0)
    assert counters_add_up(hub)


def test_another_trackers_frames_ahead_of_a_live_stream_never_fly(model):
    """Finding 1b, at the hub: while alice hovers, bob puts a take-off mime on her key stamped
    4 s ahead of her clock, frame for frame with hers."""
    clock = Clock()
    hub = StreamHub(*model, clock=clock)
    alice = mime_frames("hover", 0.0, seconds=8.0)
    bob = mime_frames("take_off", 4.0, seconds=8.0)
    decisions = []
    pairs = list(zip(alice, bob, strict=False))
    for (_, mine), (_, his) in pairs:
        clock.now += 1 / 30
        decisions.append(hub.ingest("alice", mine))
        decisions.append(hub.ingest("alice", his))
    made = [d for d in decisions if d is not None]
    assert made and all(d.behaviour != "take_off" for d in made)
    assert hub.metrics.frames_accepted == len(pairs)  # every one of alice's, none of bob's
    assert counters_add_up(hub)


def flood(hub, clock, seconds: float, pilot: str | None, pilot_start: float, keys: int = 1000):
    """``keys`` junk users at 300 puts a second in rotation; a pilot at 30 frames a second
    from ``pilot_start`` (wall seconds into the flood). Returns the pilot's accepted frames."""
    accepted = 0
    for step in range(int(seconds * 300)):
        clock.now += 1 / 300
        hub.ingest(f"junk{step % keys}", still(step / 300))
        elapsed = step / 300
        if pilot is not None and elapsed >= pilot_start and step % 10 == 0:
            before = hub.metrics.frames_accepted
            hub.ingest(pilot, still(elapsed))
            accepted += hub.metrics.frames_accepted > before
    return accepted


def test_a_key_flood_cannot_keep_a_new_pilot_out(model):
    """Finding 3: 1,000 user keys at 300 puts/s kept 16 alive and a pilot who started after
    them was never admitted. One pool (no access policy): a user's frame rate keeps it in."""
    clock = Clock()
    hub = StreamHub(*model, max_users=16, clock=clock)
    accepted = flood(hub, clock, 10.0, "alice", pilot_start=5.0)
    assert accepted >= 0.9 * 150 and "alice" in hub.users()


def test_one_tracker_cannot_exhaust_the_users_of_another(model):
    """Finding 3 with trackers known (``owner``): bob's tracker may publish any user, alice's
    only alice; bob's flood fills his own quota and never alice's slot."""
    clock = Clock()
    owner = {"alice": "alice-cam"}.get
    hub = StreamHub(
        *model, max_users=16, max_users_per_tracker=8, clock=clock,
        owner=lambda user: owner(user) or "bob-cam",
    )  # fmt: skip
    flood(hub, clock, 3.0, None, 0.0)
    assert len(hub.users()) == 8  # bob's quota
    accepted = flood(hub, clock, 3.0, "alice", pilot_start=0.0)
    assert accepted == 90 and "alice" in hub.users()


def test_a_pilot_in_control_is_never_evicted(model):
    clock = Clock()
    hub = StreamHub(*model, max_users=4, clock=clock, controller=lambda: "alice")
    hub.ingest("alice", still(0.0))
    clock.now += 5.0  # alice quiet for 5 s (under the 10 s timeout), junk at full rate
    for step in range(3000):
        clock.now += 1 / 3000
        hub.ingest(f"junk{step % 50}", still(step / 300))
        for _ in range(30):
            hub.ingest(f"junk{step % 50}", still(step / 300 + _ / 1000))
    assert "alice" in hub.users()
