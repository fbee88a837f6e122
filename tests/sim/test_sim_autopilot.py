"""The autopilot in-process (no UDP): modes, auto-disarm, denied commands and failsafes."""

from __future__ import annotations

import math

import pytest

from sim.px4_types import AutopilotConfig, FlightMode, LandedState, OffboardSetpoint, Result
from sim.vehicle import SimulatedVehicle, VehicleConfig


def vehicle(**autopilot) -> SimulatedVehicle:
    config = AutopilotConfig(**{"estimator_ready_s": 0.2, **autopilot})
    return SimulatedVehicle(VehicleConfig(autopilot=config))


def advance_until(v: SimulatedVehicle, done, limit: float) -> float:
    """Simulated seconds until ``done(v)``; fails after ``limit``."""
    start = v.time
    while not done(v):
        v.advance(0.05)
        assert v.time - start < limit, f"not within {limit} simulated s"
    return v.time - start


def flying(height: float = 5.0, **autopilot) -> SimulatedVehicle:
    v = vehicle(**autopilot)
    v.advance(0.3)
    assert v.autopilot.arm().result == Result.ACCEPTED
    assert v.autopilot.takeoff(height).result == Result.ACCEPTED
    advance_until(v, lambda v: abs(v.state.height - height) < 0.05, 30.0)
    v.advance(1.0)
    assert v.autopilot.mode is FlightMode.HOLD
    assert v.state.height == pytest.approx(height, abs=0.1)
    return v


def texts(v: SimulatedVehicle) -> list[str]:
    return [text for _, text in v.autopilot.messages]


def test_arming_is_denied_until_the_estimator_is_ready():
    v = vehicle(estimator_ready_s=1.0)
    result = v.autopilot.arm()
    assert result.result == Result.DENIED
    assert "Arming denied: Resolve system health failures first" in texts(v)
    v.advance(1.1)
    assert v.autopilot.arm().result == Result.ACCEPTED
    assert v.autopilot.armed


def test_takeoff_hold_land_and_disarm_by_landing():
    v = flying(4.0)
    ap = v.autopilot
    assert "Takeoff detected" in texts(v)
    assert ap.landed_state is LandedState.IN_AIR
    v.advance(5.0)
    assert math.hypot(*v.state.position[:2]) < 0.05  # holds its spot
    assert ap.land().result == Result.ACCEPTED
    assert ap.mode is FlightMode.LAND and ap.landed_state is LandedState.LANDING
    advance_until(v, lambda v: v.autopilot.landed, 15.0)  # 3 m at 0.7, the last at 0.3 m/s
    assert ap.armed
    v.advance(2.5)
    assert not ap.armed  # disarmed 2 s after touchdown
    assert ap.mode is FlightMode.HOLD
    assert "Disarmed by landing" in texts(v)
    assert v.state.on_ground and v.state.height == 0.0


def test_takeoff_hands_over_to_hold_short_of_the_altitude_as_px4_does():
    v = vehicle()
    v.advance(0.3)
    v.autopilot.arm()
    v.autopilot.takeoff(3.0)
    advance_until(v, lambda v: v.autopilot.mode is FlightMode.HOLD, 20.0)
    assert v.state.height == pytest.approx(2.25, abs=0.1)  # PX4 SITL: Hold at 2.25 of 3 m
    creep = advance_until(v, lambda v: v.state.height > 2.7, 20.0)
    assert creep > 3.0  # the rest is climbed slowly in Hold


def test_takeoff_while_disarmed_waits_for_arming():
    v = vehicle()
    v.advance(0.3)
    assert v.autopilot.takeoff(3.0).result == Result.ACCEPTED
    v.advance(1.0)
    assert v.autopilot.mode is FlightMode.TAKEOFF and v.state.height == 0.0
    v.autopilot.arm()
    advance_until(v, lambda v: v.state.height > 2.9, 15.0)


def test_auto_disarm_when_armed_on_the_ground_without_takeoff():
    v = vehicle()
    v.advance(0.3)
    v.autopilot.arm()
    v.advance(9.0)
    assert v.autopilot.armed
    v.advance(1.5)
    assert not v.autopilot.armed
    assert "Disarmed by auto preflight disarming" in texts(v)


def test_goto_orbit_and_return_to_launch():
    v = flying(5.0)
    ap = v.autopilot
    assert ap.reposition(12.0, -6.0, -7.0).result == Result.ACCEPTED
    v.advance(10.0)
    # Arrived, just past it (PX4 SITL too runs 0.3-1 m past a goto and creeps back).
    assert v.state.position == pytest.approx((12.0, -6.0, -7.0), abs=0.6)
    v.advance(10.0)
    assert v.state.position == pytest.approx((12.0, -6.0, -7.0), abs=0.25)
    assert ap.mode is FlightMode.HOLD  # goto stays in Hold, as on PX4
    assert ap.orbit(4.0, 2.0, 0, centre=(12.0, -2.0)).result == Result.ACCEPTED
    v.advance(10.0)
    radii = []
    for _ in range(50):
        v.advance(0.1)
        radii.append(math.hypot(v.state.position[0] - 12.0, v.state.position[1] + 2.0))
    assert min(radii) > 3.7 and max(radii) < 4.45  # PX4 SITL: 4.9-5.5 m on 5 m
    # PX4 flies an orbit slower than asked (its velocity loop lags the turning setpoint)
    assert 1.1 < math.hypot(*v.state.velocity[:2]) < 1.7
    assert ap.return_to_launch().result == Result.ACCEPTED
    v.advance(60.0)
    assert not ap.armed and ap.landed
    assert math.hypot(*v.state.position[:2]) < 0.3


def test_kill_and_terminate_stop_the_motors_in_flight():
    v = flying(10.0)
    assert v.autopilot.disarm().result == Result.DENIED  # not without force in the air
    assert v.autopilot.disarm(force=True).result == Result.ACCEPTED
    v.advance(0.5)
    assert v.state.velocity[2] > 3.0  # falling
    w = flying(10.0)
    assert w.autopilot.terminate().result == Result.ACCEPTED
    w.advance(4.0)
    assert w.state.on_ground
    assert w.autopilot.arm().result == Result.DENIED  # until a reboot


@pytest.mark.parametrize(
    ("command", "expected"),
    [
        (lambda ap: ap.land(), "Land denied: not armed"),
        (lambda ap: ap.reposition(5.0, 5.0), "Reposition denied: not flying"),
        (lambda ap: ap.orbit(5.0, 1.0), "Orbit denied: not flying"),
        (lambda ap: ap.return_to_launch(), "Return denied: not flying"),
        (lambda ap: ap.start_offboard(), "Offboard denied: no recent setpoints"),
        (lambda ap: ap.set_px4_mode(4, 4), "Mission denied: no mission uploaded"),
    ],
)
def test_commands_in_the_wrong_state_are_denied_with_a_reason(command, expected):
    v = vehicle()
    v.advance(0.3)
    result = command(v.autopilot)
    assert result.result == Result.DENIED
    assert result.text == expected and expected in texts(v)


def test_unknown_modes_are_unsupported_and_bad_orbits_denied():
    v = flying()
    assert v.autopilot.set_px4_mode(9, 0).result == Result.UNSUPPORTED
    assert v.autopilot.orbit(0.2, 1.0).result == Result.DENIED
    assert v.autopilot.mode is FlightMode.HOLD


def offboard(v: SimulatedVehicle, velocity=(0.0, 0.0, 0.0)) -> None:
    ap = v.autopilot
    ap.offboard_setpoint(OffboardSetpoint(None, None, None, velocity, None, 0.0, ap.link_now))


def test_lost_offboard_setpoints_hold():
    v = flying()
    offboard(v, (2.0, 0.0, 0.0))
    assert v.autopilot.start_offboard().result == Result.ACCEPTED
    for _ in range(20):  # 2 s of setpoints at 10 Hz
        offboard(v, (2.0, 0.0, 0.0))
        v.advance(0.1)
    # PX4 SITL reached ~1.6 m/s of 2 (its velocity integral takes up the drag slowly).
    assert v.state.velocity[0] == pytest.approx(1.5, abs=0.3)
    assert v.autopilot.mode is FlightMode.OFFBOARD
    v.advance(1.5)  # setpoints stop
    assert v.autopilot.mode is FlightMode.HOLD and v.autopilot.failsafe
    assert any("offboard setpoints lost" in t for t in texts(v))
    v.advance(4.0)
    assert math.hypot(*v.state.velocity) < 0.1


def test_lost_offboard_can_land_instead():
    v = flying(offboard_loss_action="land")
    offboard(v)
    v.autopilot.start_offboard()
    v.advance(1.5)
    assert v.autopilot.mode is FlightMode.LAND


@pytest.mark.parametrize(("action", "mode"), [("rtl", FlightMode.RTL), ("land", FlightMode.LAND)])
def test_lost_ground_station_returns_or_lands(action, mode):
    v = flying(gcs_loss_action=action, gcs_loss_timeout_s=3.0)
    ap = v.autopilot
    ap.reposition(60.0, 0.0)
    ap.gcs_heartbeat()
    for _ in range(4):
        v.advance(0.5)
        ap.gcs_heartbeat()
    assert ap.mode is FlightMode.HOLD
    v.advance(2.4)  # heartbeats stop: PX4 counts the station as there 2.5 s more...
    assert not ap.failsafe
    v.advance(3.6)  # ... then COM_DL_LOSS_T, then Hold for COM_FAIL_ACT_T (5 s) first...
    assert ap.mode is FlightMode.HOLD and ap.failsafe
    assert math.hypot(*v.state.velocity[:2]) > 1.0  # PX4's Hold does not stop the goto
    assert "Failsafe activated: entering Hold for 5 seconds" in texts(v)
    v.advance(5.0)  # ... then acts
    assert v.state.position[0] > 30.0  # the goto went on meanwhile, as on PX4
    assert ap.mode is mode
    assert "Connection to ground station lost" in texts(v)
    ap.gcs_heartbeat()
    v.advance(0.1)
    assert "GCS connection regained" in texts(v)
    v.advance(80.0)
    assert ap.landed and not ap.armed
    if action == "rtl":
        assert math.hypot(*v.state.position[:2]) < 0.5


@pytest.mark.parametrize(("action", "mode"), [("hold", FlightMode.HOLD), ("land", FlightMode.LAND)])
def test_geofence_breach_holds_or_lands(action, mode):
    v = flying(geofence_radius=15.0, geofence_altitude=30.0, geofence_action=action)
    ap = v.autopilot
    assert ap.reposition(30.0, 0.0).result == Result.DENIED  # target outside the fence
    offboard(v, (4.0, 0.0, 0.0))
    ap.start_offboard()
    for _ in range(60):
        offboard(v, (4.0, 0.0, 0.0))
        v.advance(0.1)
        if ap.mode is not FlightMode.OFFBOARD:
            break
    assert ap.mode is mode
    assert "Geofence breached" in texts(v)
    v.advance(5.0)
    # Braked near the fence: 4 m/s needs 5-6 m on PX4 SITL (docs/safety.md).
    assert math.hypot(*v.state.position[:2]) < 21.0


def test_low_battery_lands_and_prevents_arming():
    config = VehicleConfig(battery=0.08, autopilot=AutopilotConfig(estimator_ready_s=0.2))
    v = SimulatedVehicle(config)
    v.advance(0.3)
    v.autopilot.arm()
    v.autopilot.takeoff(3.0)
    v.advance(10.0)
    v.state.battery_charge = 0.069  # as if the pack ran down
    v.advance(0.1)
    assert v.autopilot.mode is FlightMode.LAND
    assert "Critical battery level! Landing" in texts(v)
    v.advance(20.0)
    assert v.autopilot.landed and not v.autopilot.armed
    assert v.autopilot.arm().result == Result.DENIED
    assert "Arming denied: battery critically low" in texts(v)


def test_seeded_noise_makes_reproducible_drift():
    def hover(seed):
        config = VehicleConfig(noise=True, wind=(2.0, 1.0), wind_gust=0.8, seed=seed)
        v = SimulatedVehicle(config)
        v.place_in_air(0.0, 0.0, 5.0)
        v.advance(5.0)
        return v.state.position

    assert hover(3) == hover(3)
    assert hover(3) != hover(4)
    assert 0.01 < math.hypot(*hover(3)[:2]) < 1.5


def test_the_ground_station_back_during_the_hold_cancels_the_failsafe():
    v = flying(gcs_loss_action="land", gcs_loss_timeout_s=3.0)
    ap = v.autopilot
    ap.gcs_heartbeat()
    v.advance(6.0)
    assert ap.mode is FlightMode.HOLD and ap.failsafe
    v.advance(2.0)
    ap.gcs_heartbeat()  # back within COM_FAIL_ACT_T: no landing, it holds
    v.advance(5.0)
    assert ap.mode is FlightMode.HOLD and not ap.landed


def test_nav_dll_act_and_com_dl_loss_t_are_px4_int_parameters():
    """The service sets them at connect with MAVSDK's set_param_int (PX4's INT32, sent
    bytewise); tests/service/test_vehicle_identity.py checks it end to end."""
    from sim.commands import INT_PARAMETERS, NAV_DLL_ACT

    assert {"NAV_DLL_ACT", "COM_DL_LOSS_T"} <= INT_PARAMETERS
    assert NAV_DLL_ACT == {0: "none", 1: "hold", 2: "rtl", 3: "land"}
