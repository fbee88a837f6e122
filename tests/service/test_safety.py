"""Every gate of :class:`service.safety.SafetyGate`, on hand-made decisions (pure, fast)."""

from __future__ import annotations

import ast
import math
import subprocess
import sys
from pathlib import Path

import pytest

import service.safety
from recogniser.types import BEHAVIOURS, NO_GESTURE, Decision, Reason
from service.safety import SafetyGate, SafetySettings
from service.types import DroneState, Intent


def decision(
    behaviour: str, confidence: float = 0.95, reason: Reason = Reason.CLASSIFIED, time: float = 1.0
) -> Decision:
    """A stream decision for ``behaviour`` at ``confidence``, at ``time`` (the frames' clock)."""
    others = {*BEHAVIOURS, NO_GESTURE} - {behaviour}
    share = (1.0 - confidence) / len(others)
    probabilities = {behaviour: confidence, **dict.fromkeys(others, share)}
    return Decision(
        time, behaviour, behaviour, probabilities, time - 1.5, time, False, None, reason
    )


def feed(g: SafetyGate, behaviour: str, t: float, drone=None, user="alice", user_ned=None, **kw):
    """``g.on_decision`` for one decision of ``user`` made at ``t`` (frames and caller alike)."""
    return g.on_decision(user, decision(behaviour, time=t, **kw), t, drone, user_ned)


def flying(north: float = 5.0, east: float = 0.0, height: float = 3.0) -> DroneState:
    return DroneState(
        connected=True,
        armed=True,
        in_air=True,
        flight_mode="HOLD",
        field_ned=(north, east, -height),
        relative_altitude_m=height,
        latitude_deg=47.4,
        longitude_deg=8.5,
        battery_percent=90.0,
        updated_monotonic=0.0,
    )


def on_ground(north: float = 0.0, east: float = 0.0) -> DroneState:
    return DroneState(
        connected=True,
        armed=False,
        in_air=False,
        flight_mode="HOLD",
        field_ned=(north, east, 0.0),
        relative_altitude_m=0.0,
        latitude_deg=47.4,
        longitude_deg=8.5,
        battery_percent=90.0,
        updated_monotonic=0.0,
    )


def gate(**settings) -> SafetyGate:
    """A gate with gesture control on and alice in control."""
    g = SafetyGate(SafetySettings(gesture_control=True, **settings))
    g.take_control("alice")
    return g


def hold(g: SafetyGate, behaviour: str, seconds: float = 0.6, step: float = 0.2, **kw):
    """Feed the same behaviour every ``step`` s from t=0; the intents it earned (not None)."""
    drone = kw.pop("drone", None)
    out = []
    t = kw.pop("start", 0.0)
    for _ in range(round(seconds / step) + 1):
        intent = feed(g, behaviour, t, drone, **kw)
        if intent is not None:
            out.append((t, intent))
        t += step
    return out


def test_gesture_control_is_off_by_default_and_refuses() -> None:
    g = SafetyGate(SafetySettings())
    g.take_control("alice")
    assert not g.enabled
    assert hold(g, "land", seconds=2.0) == []
    assert g.counters == {"disabled": 11}


def test_a_decided_behaviour_gives_one_intent_at_once() -> None:
    """The stream's vote and dwell are the one mechanism: what it decides acts on its first
    decision, once (one intent per run, not one per window)."""
    g = gate()
    intents = hold(g, "land", seconds=2.0)  # 11 decisions, 0.2 s apart
    assert len(intents) == 1
    t, intent = intents[0]
    assert t == 0.0
    assert intent == Intent("land", "alice", reason=intent.reason)
    assert intent.reason.startswith("land (confidence 0.95")
    assert g.counters == {"duplicate": 10}


def test_a_new_behaviour_acts_at_once() -> None:
    g = gate()
    assert feed(g, "land", 0.0, None) is not None
    assert feed(g, "hover", 0.4, None) is not None  # a new run
    assert feed(g, "hover", 0.5, None) is None


def test_the_same_behaviour_again_after_a_pause_acts_again() -> None:
    g = gate()
    assert len(hold(g, "hover")) == 1
    hold(g, "no_gesture", start=1.0)
    assert len(hold(g, "hover", start=2.0)) == 1
    assert g.counters["no gesture"] == 4


def test_only_the_controller_flies() -> None:
    g = gate()
    assert hold(g, "land", user="bob") == []
    assert g.counters == {"not controller": 4}
    g.take_control("bob")  # alice has control: refused, counted
    assert g.controller == "alice"
    assert g.counters["control taken"] == 1
    g.release()
    assert g.controller is None
    assert hold(g, "land", start=10.0) == []
    g.take_control("bob")
    hold(g, "no_gesture", user="bob", start=15.0)  # his land began before he had control
    assert len(hold(g, "land", user="bob", start=20.0)) == 1
    with pytest.raises(ValueError, match="non-empty"):
        g.take_control("")


def test_the_gate_adds_no_confidence_threshold_of_its_own() -> None:
    """A behaviour the stream decided at its enter threshold acts: a second threshold here
    refused half of what the recogniser decided (docs/method-choices.md)."""
    g = gate()
    assert len(hold(g, "land", confidence=0.61)) == 1
    assert len(hold(g, "circle", confidence=0.65, start=10.0, drone=flying())) == 1
    assert "low confidence" not in g.counters


def test_no_gesture_and_unknown_behaviours_are_refused() -> None:
    g = gate()
    assert hold(g, "no_gesture") == []
    assert hold(g, "wave", start=5.0) == []
    assert g.counters == {"no gesture": 4, "unknown behaviour": 4}


def test_a_behaviour_under_way_when_control_is_enabled_does_not_act() -> None:
    g = SafetyGate(SafetySettings())
    g.take_control("alice")
    assert hold(g, "land", seconds=1.0) == []  # disabled
    g.enable(True)
    assert hold(g, "land", seconds=1.0, start=1.2) == []  # the same run: begin again
    assert g.counters["duplicate"] == 6
    hold(g, "no_gesture", start=3.0)
    assert len(hold(g, "land", start=4.0)) == 1


def test_a_behaviour_under_way_when_its_user_takes_control_does_not_act() -> None:
    g = SafetyGate(SafetySettings(gesture_control=True))
    assert hold(g, "land") == []
    g.take_control("alice")
    assert hold(g, "land", start=0.8) == []
    assert g.counters == {"not controller": 4, "duplicate": 4}


def test_stop_always_works_and_latches_gestures_off() -> None:
    for start_enabled in (True, False):
        g = gate()
        g.enable(start_enabled)
        intent = g.stop("rest")
        assert intent.action == "stop" and intent.source == "rest"
        assert not g.enabled
        assert hold(g, "land", start=5.0) == []
        g.enable(True)  # only enabling again turns gestures back on
        hold(g, "no_gesture", start=10.0)
        assert len(hold(g, "land", start=20.0)) == 1


def test_take_off_height_is_clamped_to_the_maximum() -> None:
    g = gate(takeoff_height_m=15.0, max_height_m=10.0, user_position_ned=(8.0, 0.0, 0.0))
    [(_, intent)] = hold(g, "take_off", drone=on_ground())
    assert intent.action == "take_off" and intent.height_m == 10.0
    g = gate()
    [(_, intent)] = hold(g, "take_off", drone=None)  # no vehicle configured
    assert intent.height_m == 3.0


def test_take_off_is_refused_in_the_air_and_outside_the_fence() -> None:
    g = gate()
    assert hold(g, "take_off", drone=flying()) == []
    assert g.counters == {"already in the air": 1, "duplicate": 3}
    g = gate(geofence_radius_m=20.0)
    assert hold(g, "take_off", drone=on_ground(north=15.0, east=15.0)) == []
    assert g.counters == {"geofence": 1, "duplicate": 3}


def test_summon_stops_short_of_the_user_at_the_drone_height() -> None:
    g = gate(summon_stop_distance_m=2.0, user_position_ned=(1.0, 1.0, 0.0))
    [(_, intent)] = hold(g, "summon", drone=flying(north=9.0, east=7.0, height=4.0))
    assert intent.action == "summon"
    north, east, down = intent.target_ned  # type: ignore[misc]
    assert math.hypot(north - 1.0, east - 1.0) == pytest.approx(2.0)
    assert (north - 1.0) / (east - 1.0) == pytest.approx(8.0 / 6.0)  # on the drone's side
    assert down == pytest.approx(-4.0)


def test_summon_target_is_clamped_into_the_fence_and_below_the_ceiling() -> None:
    g = gate(geofence_radius_m=20.0, user_position_ned=(30.0, 0.0, 0.0), max_height_m=10.0)
    target = g.summon_target((10.0, 0.0, -12.0))
    assert target == pytest.approx((20.0, 0.0, -10.0))
    g = gate(user_position_ned=(0.0, 0.0, 0.0))
    assert g.summon_target((0.0, 0.0, -3.0)) == pytest.approx((3.5, 0.0, -3.0))


def test_summon_flies_towards_the_tracked_user_when_the_tracker_says_where() -> None:
    g = gate(summon_stop_distance_m=2.0, user_position_ned=(0.0, 0.0, 0.0))
    drone = flying(north=2.0, east=10.0, height=3.0)
    [(_, intent)] = hold(g, "summon", drone=drone, user_ned=(-4.0, 10.0, 0.0))
    assert intent.target_ned == pytest.approx((-2.0, 10.0, -3.0))  # 2 m short, drone's side
    assert intent.reason.endswith("towards the tracked user")
    g = gate(summon_stop_distance_m=2.0, user_position_ned=(0.0, 0.0, 0.0))
    [(_, intent)] = hold(g, "summon", drone=drone, user_ned=None)  # not tracked: configured
    assert math.hypot(*intent.target_ned[:2]) == pytest.approx(2.0)  # type: ignore[index]


def test_a_tracked_user_outside_the_fence_is_refused() -> None:
    # (a malformed user_ned never gets this far: contract.payload refuses the frame)
    g = gate(geofence_radius_m=20.0)
    assert hold(g, "summon", drone=flying(), user_ned=(25.0, 0.0, 0.0)) == []
    assert g.counters == {"user outside geofence": 1, "duplicate": 3}


def test_summon_and_circle_need_a_flying_drone_with_a_position() -> None:
    g = gate()
    assert hold(g, "summon", drone=on_ground()) == []
    assert hold(g, "circle", drone=None, start=5.0) == []
    blind = flying()
    blind.field_ned = None
    assert hold(g, "summon", drone=blind, start=10.0) == []
    assert g.counters["not in the air"] == 1
    assert g.counters["no position"] == 2


def test_circle_must_fit_in_the_fence_and_under_the_ceiling() -> None:
    g = gate(geofence_radius_m=20.0, orbit_radius_m=2.0, max_height_m=10.0)
    assert hold(g, "circle", drone=flying(north=19.0)) == []
    hold(g, "no_gesture", start=3.0)
    assert hold(g, "circle", drone=flying(height=11.0), start=5.0) == []
    assert g.counters["geofence"] == 1 and g.counters["height"] == 1
    hold(g, "no_gesture", start=8.0)
    [(_, intent)] = hold(g, "circle", drone=flying(north=17.0), start=10.0)
    assert intent.radius_m == 2.0


def test_no_orbit_swings_the_drone_closer_to_the_user_than_a_summon_stops() -> None:
    g = gate(orbit_radius_m=2.0, summon_stop_distance_m=2.0, user_position_ned=(8.0, 0.0, 0.0))
    [(_, summon)] = hold(g, "summon", drone=flying(north=0.0))
    hold(g, "no_gesture", start=3.0)
    # Where the summon stopped, 2 m from the user: a 2 m orbit there would cross the user.
    assert hold(g, "circle", drone=flying(*summon.target_ned[:2]), start=5.0) == []  # type: ignore[index,misc]
    assert g.counters["too close to the user"] == 1
    hold(g, "no_gesture", start=8.0)
    # 4.5 m from the user, a 2 m orbit flown 0.5 m wide passes 2 m from them: allowed.
    [(_, circle)] = hold(g, "circle", drone=flying(north=3.5), start=10.0)
    assert circle.action == "circle"
    hold(g, "no_gesture", start=13.0)
    far_from_config = flying(north=-8.0)  # 16 m from the configured user, 1 m from the tracked
    assert hold(g, "circle", drone=far_from_config, start=15.0, user_ned=(-7.0, 0.0, 0.0)) == []
    assert g.counters["too close to the user"] == 2


def test_take_off_is_refused_within_the_safety_distance_of_the_user() -> None:
    """PX4: a first flight landed 1.75 m from the user and the next take-off climbed there."""
    g = gate(user_position_ned=(1.0, 1.0, 0.0))
    assert feed(g, "take_off", 0.0, on_ground(north=2.0, east=1.5)) is None  # 1.1 m away
    assert g.last_refusal_words.startswith("take-off 1.1 m from the user, nearer than the")
    assert hold(g, "take_off", drone=on_ground(north=2.0, east=1.5), start=0.2) == []
    assert g.counters["too close to the user"] == 1
    hold(g, "no_gesture", start=2.0)
    [(_, intent)] = hold(g, "take_off", drone=on_ground(north=3.2, east=1.0), start=4.0)
    assert intent.action == "take_off"  # 2.2 m away
    g = gate(user_position_ned=(10.0, 0.0, 0.0))  # configured far, tracked next to it
    assert hold(g, "take_off", drone=on_ground(), user_ned=(0.5, 0.5, 0.0)) == []
    assert g.counters["too close to the user"] == 1


def test_a_summon_ends_short_of_the_safety_distance_by_a_braking_margin() -> None:
    settings = SafetySettings()
    assert (settings.safety_distance_m, settings.summon_stop_distance_m) == (2.0, 3.5)
    with pytest.raises(ValueError, match="at least safety_distance_m"):
        SafetySettings(summon_stop_distance_m=1.5)


def test_land_and_hover_always_pass_the_state_gates() -> None:
    g = gate()
    assert len(hold(g, "land", drone=on_ground())) == 1
    assert len(hold(g, "hover", drone=None, start=5.0)) == 1


def test_a_stalled_stream_hovers_a_flying_drone_once() -> None:
    g = gate(stall_s=1.0)
    assert g.on_tick(0.0, {"alice": 0.1}, flying()) is None
    intent = g.on_tick(1.0, {"alice": 1.5, "bob": 0.0}, flying())
    assert intent is not None and intent.action == "hover" and intent.source == "safety"
    assert "stalled" in intent.reason
    assert g.on_tick(1.1, {"alice": 1.6}, flying()) is None  # not every tick
    assert g.on_tick(1.2, {"alice": 0.0}, flying()) is None  # recovered
    assert g.on_tick(3.0, {}, flying()) is not None  # never seen counts as stalled
    assert g.failsafes == {"stalled": 2}


def test_lost_tracking_hovers_a_flying_drone_once() -> None:
    g = gate()
    feed(g, "no_gesture", 0.0, flying(), reason=Reason.TRACKING_LOST)
    intent = g.on_tick(0.1, {"alice": 0.0}, flying())
    assert intent is not None and intent.action == "hover"
    assert g.on_tick(0.2, {"alice": 0.0}, flying()) is None
    feed(g, "no_gesture", 0.3, flying(), reason=Reason.ARMS_AT_REST)
    assert g.on_tick(0.4, {"alice": 0.0}, flying()) is None
    assert g.failsafes == {"tracking lost": 1}


def test_no_failsafe_hover_on_the_ground_without_control_or_when_disabled() -> None:
    g = gate()
    assert g.on_tick(0.0, {}, on_ground()) is None
    assert g.on_tick(0.0, {}, None) is None
    g.release()
    assert g.on_tick(0.0, {}, flying()) is None
    g.take_control("alice")
    g.enable(False)
    assert g.on_tick(0.0, {}, flying()) is None
    g.enable(True)
    assert g.on_tick(0.0, {}, flying()) is not None


@pytest.mark.parametrize(
    "bad",
    [
        {"max_gap_s": 0.0},
        {"max_gap_s": math.nan},
        {"stall_s": 0.0},
        {"max_height_m": math.inf},
        {"geofence_radius_m": 2.0, "orbit_radius_m": 2.0},
        {"user_position_ned": (0.0, 0.0)},
    ],
)
def test_settings_are_checked(bad: dict) -> None:
    with pytest.raises(ValueError):
        SafetySettings(**bad)


def test_settings_accept_a_list_for_the_user_position() -> None:
    assert SafetySettings(user_position_ned=[1, 2, 0]).user_position_ned == (1.0, 2.0, 0.0)  # type: ignore[arg-type]


def test_the_gate_is_pure() -> None:
    """No mavsdk (a native library) behind the gate, and no asyncio or I/O in it."""
    code = "import sys, service.safety; print('mavsdk' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
    tree = ast.parse(Path(service.safety.__file__).read_text())
    imported = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            imported |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            imported.add((node.module or "").split(".")[0])
    assert imported <= {"__future__", "logging", "math", "dataclasses", "recogniser", "types", ""}


def _at(behaviour: str, time: float, confidence: float = 0.95) -> Decision:
    """A decision of ``behaviour`` at ``time`` on the frames' clock."""
    others = {*BEHAVIOURS, NO_GESTURE} - {behaviour}
    probabilities = {behaviour: confidence, **dict.fromkeys(others, (1 - confidence) / 5)}
    return Decision(time, behaviour, behaviour, probabilities, time - 1.5, time, False)


def test_nothing_is_carried_across_a_gap_in_the_decisions() -> None:
    """A run's clock must not run on through a tracking gap: the first decision after a 3 s
    gap may not act because the behaviour had been decided before it."""
    g = SafetyGate(SafetySettings(gesture_control=True))
    g.take_control("alice")
    before = g.on_decision("alice", _at("hover", 0.0), 0.0, flying())
    after = g.on_decision("alice", _at("hover", 3.0), 3.0, flying())
    assert after is None
    assert before is not None  # the stream had decided it: acted at once, not after the gap
