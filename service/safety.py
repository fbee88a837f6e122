"""The safety gates between recognised behaviours and the drone: pure logic, no I/O.

A user's :class:`~recogniser.types.Decision` becomes an :class:`~service.types.Intent` only
if it passes every gate, in this order; the first gate that says no is counted in
:attr:`SafetyGate.counters` under its :class:`~service.types.Refusal`:

=================  ==========================================================================
reason             refused because
=================  ==========================================================================
disabled           gesture control is off (the default; :meth:`SafetyGate.enable` turns it on)
not controller     the decision is not from the user who took control
no gesture         the behaviour is ``no_gesture``
unknown behaviour  the behaviour names no action
duplicate          this run of the behaviour has already been acted on (one intent per run)
already in the     take_off while flying
air
not in the air     summon or circle on the ground
no position        summon or circle before the drone has reported its position
geofence           the target (or the drone) is outside ``geofence_radius_m`` of the field
                   origin (:mod:`service.frames`)
user outside       summon towards a tracked user position outside the geofence (more
geofence           likely a tracking or calibration error than a person that far away)
height             circle while above ``max_height_m``
too close to the   take-off within ``safety_distance_m`` of the user (it would climb beside
user               them: a first flight landed 1.75 m from the user on PX4), or a circle
                   whose orbit, flown ``ORBIT_MARGIN_M`` wide, would pass nearer than that
=================  ==========================================================================

**The safety distance** (``safety_distance_m``, 2 m, horizontal): the drone is never to be
nearer the user in any phase. A summon ends ``summon_stop_distance_m`` (3.5 m) from the
user, 1.5 m short of it: PX4 slows into a goto so that a stop at any moment comes to rest
before its aim (``service.braking``), and a vehicle holding there wanders 0.3-0.6 m (the
issue-18 summon aimed at 2 m and came within 1.46-1.71 m). Take-off is refused next to the
user; landing is vertical and from a summon starts 3.5 m away; an orbit keeps its margin.

The gate has **no confidence threshold and no hold of its own**: the recogniser's stream
(:class:`recogniser.voting.HanningVote`, configured by ``RecogniserConfig``) is the one
confidence and dwell mechanism, and a behaviour it decides acts at once. (Before, the gate's
own 0.8 confidence and 0.2 s hold on top of the stream's refused 7 of 100 scripted mimes
and half of the generated people's.)

A *run* is the span during which one user's decided behaviour stays the same; it acts on its
first decision, once. A run that was already going when gesture control was enabled, or when
its user took control, never acts: the person has to begin the gesture again. A run never
spans a tracking gap: decisions more than ``max_gap_s`` apart on the frames' clock end it,
and a behaviour that carries on across the gap never acts (the stream, which forgets
everything at a gap, must decide it again from frames after it).

:meth:`SafetyGate.on_tick` watches the controlling user's stream: a stall or lost tracking
while the drone is in the air yields one ``hover`` (not one per tick) until the stream is
healthy again. Lost tracking is the stream's :attr:`~recogniser.types.Reason.TRACKING_LOST`:
the person's body (shoulders, else neck, else torso) is not tracked in the newest window. A
hand out of sight, an arm lowered, a joint a tracker lists but never sends are not lost
tracking: an orbit under way goes on. :meth:`SafetyGate.stop` always works: it latches
gesture control off and returns a ``stop`` intent.

>>> from recogniser.types import Decision
>>> gate = SafetyGate(SafetySettings(gesture_control=True))
>>> gate.take_control("alice")
>>> land = Decision(0.0, "land", "land", {"land": 0.95, "no_gesture": 0.05}, -1.5, 0.0, True)
>>> intent = gate.on_decision("alice", land, 0.0, None)
>>> intent.action, intent.source
(<Action.LAND: 'land'>, 'alice')
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

from recogniser.types import CIRCLE, HOVER, LAND, NO_GESTURE, SUMMON, TAKE_OFF, Decision, Reason

from .types import Action, DroneState, Failsafe, Intent, Refusal

log = logging.getLogger(__name__)

ORBIT_MARGIN_M = 0.5  # an orbit may be flown this much wider than asked (PX4: +0.5 on 5 m)

ACTION_OF_BEHAVIOUR: dict[str, Action] = {
    TAKE_OFF: Action.TAKE_OFF,
    LAND: Action.LAND,
    HOVER: Action.HOVER,
    SUMMON: Action.SUMMON,
    CIRCLE: Action.CIRCLE,
}
"""The behaviours that fly the drone, and how (a library may hold others: they never do)."""


@dataclass(frozen=True)
class SafetySettings:
    """The gates' thresholds (``docs/safety.md`` says why each default).

    Parameters
    ----------
    max_gap_s : float
        Decisions further apart than this (seconds, the frames' clock) are across a tracking
        gap (the recogniser's ``max_gap``).
    stall_s : float
        Seconds without a frame from the controlling user after which a flying drone hovers.
    max_height_m : float
        Highest take-off height; no circle above it; summons fly no higher.
    geofence_radius_m : float
        Horizontal distance from the field origin (service.frames) no target may exceed.
    safety_distance_m : float
        The closest the drone may come to the user (horizontally) in any phase: take-off is
        refused nearer, an orbit may not pass nearer.
    summon_stop_distance_m : float
        How far from the user a summoned drone stops: at least the safety distance (the
        margin is what PX4's approach and hold need: 1.5 m by default).
    takeoff_height_m, orbit_radius_m : float
        Take-off height and orbit radius of the intents.
    user_position_ned : tuple of float
        Where the user stands, metres (north, east, down) from the field origin, when the
        tracker does not say (a decision's ``user_ned``, see :mod:`contract.payload`).
    gesture_control : bool
        Whether gestures fly the drone from the start. Off by default: false commands on
        everyday motion are rare but not impossible (``docs/evaluation-people.md``), so a
        person must turn it on.
    """

    max_gap_s: float = 0.5
    stall_s: float = 1.0
    max_height_m: float = 10.0
    geofence_radius_m: float = 20.0
    safety_distance_m: float = 2.0
    summon_stop_distance_m: float = 3.5
    takeoff_height_m: float = 3.0
    orbit_radius_m: float = 2.0
    user_position_ned: tuple[float, float, float] = (0.0, 0.0, 0.0)
    gesture_control: bool = False

    def __post_init__(self) -> None:
        positive = ("max_gap_s", "stall_s", "max_height_m", "geofence_radius_m")
        for name in (*positive, "takeoff_height_m", "orbit_radius_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value}")
        for name in ("safety_distance_m", "summon_stop_distance_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be a number >= 0, got {value}")
        if self.summon_stop_distance_m < self.safety_distance_m:
            raise ValueError(
                f"summon_stop_distance_m ({self.summon_stop_distance_m}) must be at least "
                f"safety_distance_m ({self.safety_distance_m})"
            )
        if self.orbit_radius_m >= self.geofence_radius_m:
            raise ValueError(
                f"orbit_radius_m ({self.orbit_radius_m}) must be smaller than "
                f"geofence_radius_m ({self.geofence_radius_m})"
            )
        user = tuple(float(c) for c in self.user_position_ned)
        if len(user) != 3 or not all(math.isfinite(c) for c in user):
            raise ValueError(
                f"user_position_ned must be three finite numbers, got {self.user_position_ned}"
            )
        object.__setattr__(self, "user_position_ned", user)  # accept lists from config files


@dataclass
class _Run:
    """One user's current decided behaviour: its newest decision's time (the frames' clock)
    and whether it has been acted on."""

    behaviour: str
    last_time: float
    acted: bool = False


class SafetyGate:
    """Turn decisions into intents, or refuse them and count why.

    Parameters
    ----------
    settings : SafetySettings

    Attributes
    ----------
    enabled : bool
        Whether gestures may fly the drone (starts as ``settings.gesture_control``).
    controller : str or None
        The user whose gestures count.
    counters : dict of Refusal to int
        Refusals by reason (see the module docstring).
    failsafes : dict of Failsafe to int
        Hovers from :meth:`on_tick` by cause (``"stalled"``, ``"tracking lost"``).
    last_refusal : Refusal or None
        The latest refusal counted: why the :meth:`on_decision` that returned None refused.
    last_refusal_words : str
        The same in words, with the numbers behind it where there are some.
    """

    def __init__(self, settings: SafetySettings):
        self.settings = settings
        self.enabled = settings.gesture_control
        self.controller: str | None = None
        self.counters: dict[Refusal, int] = {}
        self.failsafes: dict[Failsafe, int] = {}
        self.last_refusal: Refusal | None = None
        self.last_refusal_words = ""
        self._runs: dict[str, _Run] = {}
        self._last_reason: dict[str, Reason] = {}
        self._hovered = False  # the failsafe hover went out and the stream has not recovered

    # -- control -------------------------------------------------------------------------------

    def enable(self, on: bool) -> None:
        """Turn gesture control on or off. Behaviours already under way when it turns on
        never act: the person has to begin again."""
        if on and not self.enabled:
            for run in self._runs.values():
                run.acted = True
        self.enabled = bool(on)

    def take_control(self, user: str) -> None:
        """Make ``user`` the controller if nobody is; a second user is refused (counted
        ``"control taken"``) until :meth:`release`: the controller stays who it was."""
        if not isinstance(user, str) or not user:
            raise ValueError(f"a user id is a non-empty string, got {user!r}")
        if self.controller not in (None, user):
            self._count(Refusal.CONTROL_TAKEN)
            log.warning("safety: %s asked for control, %s has it", user, self.controller)
            return
        if self.controller != user:
            run = self._runs.get(user)
            if run is not None:
                run.acted = True
            self._hovered = False
        self.controller = user

    def release(self) -> None:
        """Nobody controls the drone (gestures refused ``"not controller"``)."""
        self.controller = None
        self._hovered = False

    def forget(self, user: str) -> None:
        """The service no longer tracks ``user``: drop its runs (never the controller's)."""
        if user != self.controller:
            self._runs.pop(user, None)
            self._last_reason.pop(user, None)

    def forget_all_but(self, users: set[str]) -> None:
        """:meth:`forget` every user not in ``users``."""
        for user in [u for u in self._runs if u not in users]:
            self.forget(user)
        for user in [u for u in self._last_reason if u not in users]:
            self.forget(user)

    def stop(self, source: str) -> Intent:
        """The stop that always works: gesture control latched off, a ``stop`` intent out.

        Works whether or not gestures were enabled; only :meth:`enable` turns them back on.
        """
        self.enabled = False
        return Intent(Action.STOP, source, reason="stop: gesture control off")

    # -- decisions -------------------------------------------------------------------------------

    def on_decision(
        self,
        user: str,
        decision: Decision,
        now: float,
        drone: DroneState | None,
        user_ned: tuple[float, float, float] | None = None,
    ) -> Intent | None:
        """The intent ``decision`` earns, or None (and the refusal counted).

        Parameters
        ----------
        user : str
            Whose stream made the decision.
        decision : Decision
            The stream's decision after one window.
        now : float
            The caller's monotonic clock (seconds); kept in the log of what acted when.
        drone : DroneState or None
            The vehicle's latest state (None: no vehicle configured).
        user_ned : tuple of float, optional
            Where the tracker says the user stands (NED from the field origin), if it says.
        """
        behaviour = decision.behaviour
        run = self._runs.get(user)
        across_gap = run is not None and not (
            decision.time - run.last_time <= self.settings.max_gap_s
        )
        if run is None or run.behaviour != behaviour or across_gap:
            carried = across_gap and run is not None and run.behaviour == behaviour
            # A behaviour carried on across a gap was decided on frames before it: never acts.
            run = self._runs[user] = _Run(behaviour, decision.time, acted=carried)
        run.last_time = decision.time
        self._last_reason[user] = decision.reason

        if not self.enabled:
            return self._refuse(Refusal.DISABLED)
        if user != self.controller:
            return self._refuse(Refusal.NOT_CONTROLLER)
        if behaviour == NO_GESTURE:
            return self._refuse(Refusal.NO_GESTURE)
        if behaviour not in ACTION_OF_BEHAVIOUR:
            return self._refuse(Refusal.UNKNOWN_BEHAVIOUR)
        if run.acted:
            return self._refuse(Refusal.DUPLICATE)
        run.acted = True  # whatever the outcome below, this run has had its say
        reason = f"{behaviour} (confidence {decision.confidence:.2f})"
        return self._intent(ACTION_OF_BEHAVIOUR[behaviour], user, reason, drone, user_ned)

    def on_tick(
        self, now: float, seconds_since_frame: dict[str, float], drone: DroneState | None
    ) -> Intent | None:
        """One ``hover`` when the controller's stream stalls or loses tracking mid-flight.

        Parameters
        ----------
        now : float
            The caller's monotonic clock (kept for symmetry with :meth:`on_decision`).
        seconds_since_frame : dict of str to float
            Per user, seconds since their last frame (a missing controller counts as stalled).
        drone : DroneState or None
        """
        user = self.controller
        if not self.enabled or user is None:
            self._hovered = False
            return None
        silence = seconds_since_frame.get(user, math.inf)
        if silence > self.settings.stall_s:
            cause = Failsafe.STALLED
            why = f"{user}'s stream stalled ({silence:.1f} s without a frame)"
        elif self._last_reason.get(user) == Reason.TRACKING_LOST:
            cause, why = Failsafe.TRACKING_LOST, f"{user} is no longer tracked"
        else:
            self._hovered = False
            return None
        if self._hovered or drone is None or not drone.in_air:
            return None
        self._hovered = True
        self.failsafes[cause] = self.failsafes.get(cause, 0) + 1
        return Intent(Action.HOVER, "safety", reason=why)

    # -- intents -----------------------------------------------------------------------------------

    def _intent(
        self,
        action: Action,
        user: str,
        reason: str,
        drone: DroneState | None,
        tracked: tuple[float, float, float] | None = None,
    ) -> Intent | None:
        s = self.settings
        position = drone.field_ned if drone is not None else None  # the field frame
        user_ned = s.user_position_ned if tracked is None else tracked
        if action == Action.TAKE_OFF:
            if drone is not None and drone.in_air:
                return self._refuse(Refusal.ALREADY_IN_THE_AIR)
            if position is not None and math.hypot(*position[:2]) > s.geofence_radius_m:
                return self._refuse(Refusal.GEOFENCE)
            if position is not None:
                gap = math.dist(position[:2], user_ned[:2])
                if gap < s.safety_distance_m:  # it would climb beside them
                    return self._refuse(
                        Refusal.TOO_CLOSE_TO_THE_USER,
                        f"take-off {gap:.1f} m from the user, nearer than the safety distance "
                        f"({s.safety_distance_m:g} m): step back or move the drone",
                    )
            height = min(s.takeoff_height_m, s.max_height_m)
            return Intent(Action.TAKE_OFF, user, reason, height_m=height)
        if action in (Action.LAND, Action.HOVER):
            return Intent(action, user, reason)
        if drone is not None and not drone.in_air:
            return self._refuse(Refusal.NOT_IN_THE_AIR)
        if position is None or not all(math.isfinite(c) for c in position):
            return self._refuse(Refusal.NO_POSITION)
        if action == Action.SUMMON:
            if tracked is None:
                target = self.summon_target(position)
                where = s.user_position_ned
                return Intent(Action.SUMMON, user, reason, target_ned=target, user_ned=where)
            if math.hypot(*tracked[:2]) > s.geofence_radius_m:
                return self._refuse(Refusal.USER_OUTSIDE_GEOFENCE)
            target = self.summon_target(position, tracked)
            why = f"{reason}, towards the tracked user"
            return Intent(Action.SUMMON, user, why, target_ned=target, user_ned=tracked)
        # circle: around here, so the whole circle must fit in the fence
        if math.hypot(*position[:2]) + s.orbit_radius_m > s.geofence_radius_m:
            return self._refuse(Refusal.GEOFENCE)
        if -position[2] > s.max_height_m:
            return self._refuse(Refusal.HEIGHT)
        # Take-off is refused beside the user, land is vertical, summon's path ends
        # summon_stop_distance_m short of the user on a line away from them; only an orbit
        # can swing the drone closer (PX4 flew 5 m orbits 4.9-5.5 m wide: ORBIT_MARGIN_M).
        clearance = math.dist(position[:2], user_ned[:2]) - s.orbit_radius_m - ORBIT_MARGIN_M
        if clearance < s.safety_distance_m:
            return self._refuse(
                Refusal.TOO_CLOSE_TO_THE_USER,
                f"the orbit would pass {max(0.0, clearance):.1f} m from the user, nearer than "
                f"the safety distance ({s.safety_distance_m:g} m)",
            )
        return Intent(Action.CIRCLE, user, reason, radius_m=s.orbit_radius_m)

    def summon_target(
        self,
        drone_ned: tuple[float, float, float],
        user_ned: tuple[float, float, float] | None = None,
    ) -> tuple[float, float, float]:
        """Where a summoned drone at ``drone_ned`` stops: ``summon_stop_distance_m`` from the
        user (at ``user_ned``, default the configured position) on the drone's side, at the
        drone's height (at most ``max_height_m``), inside the geofence.

        >>> gate = SafetyGate(SafetySettings())
        >>> gate.summon_target((10.0, 0.0, -3.0))
        (3.5, 0.0, -3.0)
        """
        s = self.settings
        un, ue, _ = s.user_position_ned if user_ned is None else user_ned
        dn, de = drone_ned[0] - un, drone_ned[1] - ue
        distance = math.hypot(dn, de)
        if distance < 1e-6:  # right above the user: back off towards the field origin
            dn, de = -un, -ue
            distance = math.hypot(dn, de)
            if distance < 1e-6:
                dn, de, distance = 1.0, 0.0, 1.0  # the user stands at the origin: north
        north = un + s.summon_stop_distance_m * dn / distance
        east = ue + s.summon_stop_distance_m * de / distance
        from_origin = math.hypot(north, east)
        if from_origin > s.geofence_radius_m:
            north, east = (
                north * s.geofence_radius_m / from_origin,
                east * s.geofence_radius_m / from_origin,
            )
        down = max(drone_ned[2], -s.max_height_m)
        return (north, east, down)

    def _refuse(self, reason: Refusal, words: str = "") -> Intent | None:
        """Count a refusal (``words``: why, for the console; default the reason); the None a
        gate returns."""
        self._count(reason, words)
        return None

    def _count(self, reason: Refusal, words: str = "") -> None:
        self.counters[reason] = self.counters.get(reason, 0) + 1
        self.last_refusal = reason
        self.last_refusal_words = words or reason.value


__all__ = ["ACTION_OF_BEHAVIOUR", "SafetyGate", "SafetySettings"]
