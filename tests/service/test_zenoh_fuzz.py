"""Zenoh fuzzing: seeded random payloads and keys into the running service over real Zenoh.

A service flies a hovering simulated vehicle (gesture control off, as it starts). A peer
puts ``N`` random messages (seeded): random bytes, valid frames with one part mutated
(wrong types, 400-digit numbers, deep nesting, unknown joints, far-future stamps),
oversized payloads, bad user keys, stops, and queries on odd keys. Then a real tracker
streams a mime. Nothing may raise in a Zenoh callback, every frame is counted exactly once,
the real stream is still recognised, the vehicle still hovers where it was (only stops were
asked of it), and REST still answers. ~10 s.
"""

from __future__ import annotations

import json
import math

import httpx
import numpy as np
import pytest

zenoh = pytest.importorskip("zenoh")

from contract import keys  # noqa: E402
from contract.payload import MAX_FRAME_BYTES, encode_frame  # noqa: E402
from contract.session import make_config  # noqa: E402
from recogniser.joints import JOINTS  # noqa: E402
from service.testing import loopback_endpoint, poll_until, service_in_thread  # noqa: E402
from sim import SimSettings, running  # noqa: E402
from sim.testing import free_udp_port  # noqa: E402
from tracker.publish import drain, wait_for_subscriber  # noqa: E402
from tracker.scripted_mime import scripted_session  # noqa: E402

N = 3000
SEED = 12


def _value(rng: np.random.Generator):
    """Something JSON can hold, chosen to break a careless parser."""
    choice = rng.integers(12)
    return [
        lambda: int("9" * int(rng.integers(20, 400))),
        lambda: -(10 ** int(rng.integers(300, 330))),
        lambda: float(rng.normal() * 10.0 ** rng.integers(-5, 20)),
        lambda: "x" * int(rng.integers(0, 3000)),
        lambda: True,
        lambda: None,
        lambda: [],
        lambda: {"nested": [[[[["deep"]]]]]},
        lambda: [float(c) for c in rng.normal(size=int(rng.integers(0, 6)))],
        lambda: 1e11,  # far in the future
        lambda: -1,
        lambda: "NaN",
    ][choice]()


def _mutated_frame(rng: np.random.Generator, t: float) -> bytes:
    frame = json.loads(encode_frame(t, rng.normal(size=(len(JOINTS), 3)), seq=int(t * 30)))
    where = rng.integers(6)
    if where == 0:
        frame[rng.choice(["v", "t", "seq", "joints", "user_ned"])] = _value(rng)
    elif where == 1:
        frame["joints"][str(rng.choice(JOINTS))] = _value(rng)
    elif where == 2:
        frame["joints"]["tail" + str(rng.integers(1000))] = [0.0, 0.0, 0.0]
    elif where == 3:
        del frame[str(rng.choice(list(frame)))]
    elif where == 4:
        frame["extra"] = _value(rng)
    text = json.dumps(frame, allow_nan=True)
    if where == 5:
        text = "[" * int(rng.integers(100, 6000)) + text + "]" * int(rng.integers(0, 6000))
    return text.encode()


def _user(rng: np.random.Generator) -> str:
    return str(
        rng.choice(["alice", "bob", "control", "bad user", "é", "x" * 65, "a-b_c", "mallory"])
    )


def _fuzz(endpoint: str, rng: np.random.Generator) -> tuple[int, int]:
    """Put ``N`` random messages; return (puts on joint keys, stops)."""
    joints = stops = 0
    block = zenoh.CongestionControl.BLOCK
    with zenoh.open(make_config("peer", connect=[endpoint])) as peer:
        probe = peer.declare_publisher(keys.joints("alice"))
        assert wait_for_subscriber(probe, 10)
        probe.undeclare()
        for i in range(N):
            kind = rng.integers(10)
            key = f"pantomime/{_user(rng)}/joints"
            if kind < 4:
                payload = _mutated_frame(rng, 100.0 + i / 30)
            elif kind < 6:
                payload = rng.integers(0, 256, int(rng.integers(0, 2000)), dtype=np.uint8).tobytes()
            elif kind == 6:
                payload = b"{" * int(rng.integers(MAX_FRAME_BYTES, 5 * MAX_FRAME_BYTES))
            elif kind == 7:
                payload = encode_frame(float(rng.uniform(0, 1e9)), np.zeros((len(JOINTS), 3)))
            elif kind == 8:
                peer.put(keys.STOP, rng.bytes(int(rng.integers(0, 100))), congestion_control=block)
                stops += 1
                continue
            else:
                odd = ["pantomime/**", "pantomime/*/behaviour", "pantomime/mallory/behaviour"]
                list(peer.get(str(rng.choice(odd)), timeout=2.0))
                continue
            peer.put(key, payload, congestion_control=block)
            joints += 1
        drain(peer, "alice")
    return joints, stops


@pytest.fixture(scope="module")
def hovering():
    with running(SimSettings(base_port=free_udp_port(), speed=2.0, estimator_ready_s=0.3)) as sim:
        endpoint = loopback_endpoint()
        settings = {"token": "fuzz-token-1234", "drone_url": sim.connection_urls[0]}
        with service_in_thread(zenoh_listen=[endpoint], **settings) as (service, url):
            assert poll_until(lambda: service.drone.state.connected, 30)
            sim.call(lambda: sim.vehicles[0].place_in_air(0.0, 0.0, 5.0))
            assert poll_until(lambda: service.drone.state.in_air, 30)
            yield sim, service, url, endpoint


def test_random_zenoh_traffic_breaks_nothing_and_every_frame_counts(hovering):
    sim, service, url, endpoint = hovering
    before = tuple(sim.vehicles[0].state.position)
    joints, stops = _fuzz(endpoint, np.random.default_rng(SEED))
    hub = service.hub
    assert poll_until(lambda: hub.metrics.frames_in == joints, 20), (hub.metrics, joints)
    m = hub.metrics
    assert m.frames_in == m.frames_accepted + m.frames_dropped + m.frames_rejected
    assert m.frames_dropped > N / 4 and m.dropped_by_kind.get("oversize", 0) > 0
    assert m.dropped_by_kind.get("key", 0) > 0 and m.rejected_by_reason.get("ahead", 0) > 0
    assert service._bridge.callback_errors == 0
    assert len(m.last_error) <= 300
    # A real tracker afterwards: its mime is recognised.
    track, _ = scripted_session(("take_off",), random_state=2)
    with zenoh.open(make_config("peer", connect=[endpoint])) as tracker:
        publisher = tracker.declare_publisher(
            keys.joints("carol"), congestion_control=zenoh.CongestionControl.BLOCK
        )
        for seq, (t, frame) in enumerate(zip(track.times, track.positions, strict=True)):
            publisher.put(encode_frame(t, frame, seq))
        drain(tracker, "carol")
        publisher.undeclare()
    assert poll_until(lambda: any(d.behaviour == "take_off" for d in hub.history("carol")), 10), (
        hub.history("carol")[-3:]
    )
    # Every one of carol's frames arrives (and none is still in flight when the next test
    # counts its own: the take-off is decided before her last frame)
    sent = joints + len(track.times)
    assert poll_until(lambda: hub.metrics.frames_in == sent, 10), (hub.metrics.frames_in, sent)
    # Only stops reached the drone; it hovers where it was; REST answers.
    assert poll_until(lambda: len(service.intents) >= min(stops, 200), 10)
    assert {i["action"] for i in service.intents} == {"stop"}
    assert service.drone.state.in_air and math.dist(sim.vehicles[0].state.position, before) < 1.0
    assert httpx.get(f"{url}/health").status_code == 200


# -- issue 19 ------------------------------------------------------------------------------------


def test_random_stamps_on_a_live_pilots_key_never_lock_her_out(hovering):
    """Findings 1b and 2: frames on alice's key stamped far past, far future, a few seconds
    ahead or behind her clock, one after every second real frame, while she streams a mime
    in real time: every one of her frames is accepted, none of the others."""
    import time

    _, service, _, endpoint = hovering
    hub = service.hub
    rng = np.random.default_rng(SEED + 1)
    track, _ = scripted_session(("hover",), random_state=3)
    # The earlier tests' frames may still be in the service's intake: count from a quiet hub.
    quiet = [hub.metrics.frames_in, time.monotonic()]

    def settled() -> bool:
        if hub.metrics.frames_in != quiet[0]:
            quiet[:] = [hub.metrics.frames_in, time.monotonic()]
        return time.monotonic() - quiet[1] > 1.0

    assert poll_until(settled, 30)
    accepted, rejected = hub.metrics.frames_accepted, hub.metrics.frames_rejected
    with zenoh.open(make_config("peer", connect=[endpoint])) as pilot:
        with zenoh.open(make_config("peer", connect=[endpoint])) as forger:
            mine = pilot.declare_publisher(keys.joints("dora"))
            assert wait_for_subscriber(mine, 10)
            clock0 = time.monotonic()
            n = min(track.n_frames, 120)
            for i in range(n):
                t = clock0 + i / 30
                mine.put(encode_frame(t, track.positions[i], i))
                if i % 2:
                    lie = float(rng.choice([-1e12, 1e11, 4.9, -100.0, 3.0, -3.0, 1.6, 60.0]))
                    stamp = lie if abs(lie) > 1e10 else t + lie
                    forger.put(keys.joints("dora"), encode_frame(stamp, rng.normal(size=(11, 3))))
                time.sleep(max(0.0, clock0 + (i + 1) / 30 - time.monotonic()))
            drain(pilot, "dora")
            drain(forger, "dora")
    assert poll_until(lambda: hub.metrics.frames_in >= accepted + rejected + n + n // 2, 10)
    assert hub.metrics.frames_accepted - accepted == n  # hers, all
    assert hub.metrics.frames_rejected - rejected == n // 2  # the forger's, all
    assert hub.seconds_since_frame("dora") < 5.0


def test_a_tracker_fuzzing_every_key_reaches_only_its_own_user(tmp_path):
    """Finding 1, 3 and 8 with credentials: tracker ``bob-cam`` puts random payloads on
    random users' joint and view keys; only bob's arrive, so it can neither fly alice's
    drone nor fill the service's table."""
    from contract.session import Credentials

    users = tmp_path / "users.txt"
    users.write_text("pantomime:service-secret\nbob-cam:bob-tracker-pw\n")
    endpoint = loopback_endpoint()
    rng = np.random.default_rng(SEED + 2)
    settings = dict(
        drone_url=None, zenoh_listen=[endpoint], zenoh_users_file=users,
        zenoh_services=["pantomime"], zenoh_trackers={"bob-cam": ["bob"]},
    )  # fmt: skip
    with service_in_thread(**settings) as (service, _):
        creds = Credentials("bob-cam", "bob-tracker-pw")
        with zenoh.open(make_config("client", connect=[endpoint], credentials=creds)) as bob:
            probe = bob.declare_publisher(keys.joints("bob"))
            assert wait_for_subscriber(probe, 10)
            bobs = 0
            for i in range(600):
                user = str(rng.choice(["alice", "bob", "carol", f"x{i}", "bob-2", "bo"]))
                kind = "joints" if rng.integers(4) else "view"
                payload = (
                    encode_frame(100.0 + i / 30, rng.normal(size=(11, 3)))
                    if kind == "joints"
                    else b"\xff\xd8\xff" + rng.bytes(50)
                )
                bob.put(f"pantomime/{user}/{kind}", payload)
                bobs += user == "bob" and kind == "joints"
            list(bob.get(keys.behaviour("bob"), timeout=5.0))  # after its puts
        assert poll_until(lambda: service.hub.metrics.frames_in >= bobs, 10)
        assert service.hub.users() == ["bob"] and service.hub.metrics.frames_in == bobs
        assert set(service._views) <= {"bob"}
