"""The replaying tracker: canonical frames, one increasing clock, pacing, and real Zenoh."""

from __future__ import annotations

import subprocess
import sys
import time

import numpy as np
import pytest

from contract.recording import save_recordings
from recogniser.joints import JOINTS, VEHICLE
from recogniser.synthetic_flights import synthetic_behaviours
from recogniser.track import JointTrack
from service.testing import loopback_endpoint, poll_until
from tracker.publish import ARMS, FramePacer, PacedFrame, canonical_frames, paced_frames
from tracker.scripted_mime import scripted_session


def arm_track(times, label: str = "wave") -> JointTrack:
    """A track holding only two joints, in non-canonical order."""
    times = np.asarray(times, float)
    positions = np.zeros((len(times), 2, 3))
    positions[:, 0, 1] = np.arange(len(times))  # hand_right rises
    positions[:, 1] = np.nan  # torso untracked throughout
    return JointTrack(times, positions, ("hand_right", "torso"), label=label)


def test_canonical_frames_put_joints_in_order_and_mark_the_rest_untracked() -> None:
    frames = canonical_frames(arm_track([0.0, 0.1, 0.2]))
    assert frames.shape == (3, len(JOINTS), 3)
    hand = JOINTS.index("hand_right")
    assert frames[:, hand, 1].tolist() == [0.0, 1.0, 2.0]
    others = [i for i in range(len(JOINTS)) if i != hand]
    assert np.isnan(frames[:, others]).all()


def test_a_vehicle_flight_is_not_published_as_a_person() -> None:
    flight = synthetic_behaviours(1, behaviours=("circle",), random_state=0)[0]
    assert flight.joint_names == (VEHICLE,)
    with pytest.raises(ValueError, match="no person's joints"):
        canonical_frames(flight)


def test_consecutive_tracks_continue_one_increasing_clock() -> None:
    a, b = arm_track([5.0, 5.1, 5.3]), arm_track([100.0, 100.2])
    frames = list(paced_frames([a, b, a], gap_s=1.0))
    stamps = [f.stamp for f in frames if not f.resting]
    assert stamps == pytest.approx([0.0, 0.1, 0.3, 1.3, 1.5, 2.5, 2.6, 2.8])
    assert [f.seq for f in frames] == list(range(len(frames)))


def test_the_pause_between_recordings_keeps_the_stream_alive_with_the_arms_lowered() -> None:
    """The service hovers a drone whose pilot's stream is silent for stall_s (1 s): the
    1.0 s pause between recordings did, 5-10 times a session on PX4."""
    rng = np.random.default_rng(0)
    a = JointTrack(np.arange(30) / 30.0, rng.normal(size=(30, len(JOINTS), 3)), JOINTS)
    frames = list(paced_frames([a, a], gap_s=1.0))
    stamps = np.array([f.stamp for f in frames])
    assert np.diff(stamps).max() < 0.04  # never silent longer than a frame (30 frames/s)
    resting = [f for f in frames if f.resting]
    assert len(resting) == 29  # the second recording starts at the 30th frame time
    arms = [JOINTS.index(j) for j in ARMS]
    body = [i for i in range(len(JOINTS)) if i not in arms]
    for f in resting:
        assert np.isnan(f.positions[arms]).all()
        np.testing.assert_array_equal(f.positions[body], frames[29].positions[body])


class SimulatedClock:
    """Wall time that advances only when the pacer sleeps (deterministic pacing checks)."""

    def __init__(self) -> None:
        self.now = 50.0

    def __call__(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        assert seconds > 0
        self.now += seconds


@pytest.mark.parametrize("speed", [1.0, 2.0])
def test_the_pacer_sends_each_frame_at_its_stamp_divided_by_the_speed(speed: float) -> None:
    clock, sent_at = SimulatedClock(), []
    pacer = FramePacer(lambda f: sent_at.append(clock() - 50.0), speed, clock, clock.sleep)
    frames = [PacedFrame(t, np.zeros((len(JOINTS), 3)), i) for i, t in enumerate([0, 0.5, 2.0])]
    assert pacer.run(frames) == 3
    assert sent_at == pytest.approx([0.0, 0.5 / speed, 2.0 / speed])


def test_the_pacer_refuses_a_bad_speed_and_speed_zero_never_sleeps() -> None:
    with pytest.raises(ValueError, match="speed"):
        FramePacer(lambda f: None, float("nan"))
    clock = SimulatedClock()
    pacer = FramePacer(lambda f: None, 0.0, clock, clock.sleep)
    pacer.run(PacedFrame(t, np.zeros((len(JOINTS), 3)), 0) for t in (0.0, 10.0, 20.0))
    assert clock.now == 50.0


# -- over real Zenoh on loopback ----------------------------------------------------------------

zenoh = pytest.importorskip("zenoh")


@pytest.fixture(scope="module")
def model():
    from contract.fitted import shipped_rejection
    from recogniser.model import BehaviourModel
    from recogniser.pipeline import fit_library

    pipeline, config = fit_library(synthetic_behaviours(60, random_state=0))
    return BehaviourModel.from_pipeline(pipeline).with_rejection(shipped_rejection()), config


def test_published_recordings_reach_the_service_and_are_recognised(model) -> None:
    from contract.session import make_config
    from service.hub import StreamHub
    from service.zenoh_bridge import ZenohBridge
    from tracker.publish import publish_tracks

    endpoint = loopback_endpoint()
    hub = StreamHub(*model)
    track, _ = scripted_session(("take_off",), random_state=2)
    with ZenohBridge(hub, make_config(listen=[endpoint])):
        with zenoh.open(make_config(connect=[endpoint])) as session:
            sent = publish_tracks(
                session, "carol", [track, track], 4.0, (5, 1, 0), wait_for_subscriber_s=10.0
            )
            assert poll_until(lambda: hub.metrics.frames_in >= sent)
    assert sent == len(list(paced_frames([track] * 2)))  # the recordings and the pause
    assert hub.metrics.frames_dropped == 0 and hub.rejected_frames() == 0  # stamps increase
    assert [d.behaviour for d in hub.history("carol") if d.changed].count("take_off") == 2
    assert hub.user_position("carol") == (5.0, 1.0, 0.0)


class SlowHub:
    """A service that needs 0.5 ms per frame: the link backs up during a fast replay."""

    def __init__(self, hub) -> None:
        self.hub = hub

    def ingest(self, user: str, payload: bytes):
        time.sleep(0.0005)
        return self.hub.ingest(user, payload)

    def __getattr__(self, name: str):
        return getattr(self.hub, name)


def test_a_fast_replay_to_a_slow_service_loses_no_frames_when_the_session_closes(model) -> None:
    from contract.session import make_config
    from service.hub import StreamHub
    from service.zenoh_bridge import ZenohBridge
    from tracker.publish import publish_tracks

    endpoint = loopback_endpoint()
    hub = StreamHub(*model)
    track, _ = scripted_session(("land",), random_state=4)
    with ZenohBridge(SlowHub(hub), make_config(listen=[endpoint])):  # type: ignore[arg-type]
        with zenoh.open(make_config(connect=[endpoint])) as session:
            sent = publish_tracks(session, "erin", [track] * 16, speed=0, wait_for_subscriber_s=5)
        # The publishing session is closed: what had not reached the service is lost.
        assert poll_until(lambda: hub.metrics.frames_in >= sent, 10.0), hub.metrics.frames_in
    assert sent == len(list(paced_frames([track] * 16))) and hub.metrics.frames_in == sent


def _pantomime(*args: str) -> subprocess.CompletedProcess:
    command = [sys.executable, "-m", "cli", "publish", *args]
    return subprocess.run(command, capture_output=True, text=True, timeout=120)


def test_pantomime_publish_replays_a_recording_folder(model, tmp_path) -> None:
    from contract.session import make_config
    from service.hub import StreamHub
    from service.zenoh_bridge import ZenohBridge

    track, _ = scripted_session(("land",), random_state=4)
    save_recordings(tmp_path / "mine", [track.relabelled("land")])
    endpoint = loopback_endpoint()
    hub = StreamHub(*model)
    with ZenohBridge(hub, make_config(listen=[endpoint])):
        done = _pantomime(
            str(tmp_path / "mine"), "--user", "dave", "--speed", "0", "--loop", "2",
            "--connect", endpoint,
        )  # fmt: skip
        assert done.returncode == 0, done.stderr
        expected = len(list(paced_frames([track] * 2)))  # the recordings and the pause
        assert poll_until(lambda: hub.metrics.frames_in >= expected, 10.0)
    assert f"sent {expected} frames" in done.stdout
    assert hub.users() == ["dave"] and hub.metrics.frames_dropped == 0


@pytest.mark.parametrize(
    ("args", "says"),
    [
        (["--scripted", "take_off,backflip"], "--scripted takes mimes from"),
        (["--scripted", "land", "--user", "not/ok"], "user id 'not/ok'"),
        (["/no/such/recordings"], "/no/such/recordings"),
        (["--scripted", "land", "--loop", "0"], "--loop must be >= 1"),
    ],
)
def test_pantomime_publish_bad_input_is_one_line_and_exit_2(args, says: str) -> None:
    done = _pantomime(*args)
    assert done.returncode == 2
    assert says in done.stderr and done.stderr.count("\n") == 1
    assert "Traceback" not in done.stderr


def test_pantomime_publish_refuses_a_vehicle_recording(tmp_path) -> None:
    save_recordings(tmp_path / "flights", synthetic_behaviours(1, random_state=0))
    done = _pantomime(str(tmp_path / "flights"), "--speed", "0")
    assert done.returncode == 2 and "no person's joints" in done.stderr


def test_pantomime_publish_without_a_router_gives_up_with_one_line() -> None:
    done = _pantomime("--scripted", "land", "--mode", "client", "--connect", loopback_endpoint(),
                      "--wait", "1")  # fmt: skip
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert "no Zenoh session after 1 s" in done.stderr and done.stderr.count("\n") == 1


def test_a_tracker_started_before_its_router_waits_for_it(model) -> None:
    from contract.session import make_config
    from service.hub import StreamHub
    from service.zenoh_bridge import ZenohBridge

    endpoint = loopback_endpoint()
    tracker = subprocess.Popen(
        [sys.executable, "-m", "cli", "publish", "--scripted", "hover", "--speed", "0",
         "--mode", "client", "--connect", endpoint, "--wait", "30", "--user", "erin"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        time.sleep(3.0)  # the scenario: for 3 s the tracker runs with no router to reach
        assert tracker.poll() is None
        hub = StreamHub(*model)
        with ZenohBridge(hub, make_config("router", listen=[endpoint])):
            out, err = tracker.communicate(timeout=60)
            assert tracker.returncode == 0, err
            sent = int(out.split("sent ")[1].split()[0])
            assert poll_until(lambda: hub.metrics.frames_in >= sent, 10.0)
        assert hub.users() == ["erin"] and sent > 100
    finally:
        if tracker.poll() is None:
            tracker.kill()
