"""Scoring the deployed path: frames as a tracker sends them, through the service's hub and
safety gate with its default settings, to the intents the drone would be given.

What runs is the product's code: every frame is encoded with
:func:`contract.payload.encode_frame` (every canonical joint, ``null`` where the tracker sent
none) and handed to :meth:`service.hub.StreamHub.ingest`; every decision goes to
:meth:`service.safety.SafetyGate.on_decision` (gesture control on, the person in control),
and the gate's failsafe is ticked every 0.2 s as the running service ticks it
(:data:`service.runtime.TICK_S`), with the silence since the last frame. Time is the frames'
clock throughout, the hub's receive clock included (a live tracker's frames arrive as fast
as their clock runs, so the hub's rules on frames ahead of the clock and silent users see
the recording as they would see it live); the recording plays as fast as the machine goes.

**The stand-in drone.** A real vehicle cannot fly hours of recordings, and a recording's
mimes come in an order no flight would allow (a summon before any take-off). The stand-in is
a drone always in the state the decided behaviour needs: 8 m north of home (the user is
at home), on the ground for a take-off, in the air at 3 m otherwise, so the gate's vehicle
checks (in the air, geofence, height, distance from the user) never refuse. What is counted
is exactly what the recogniser and the gate's decision path (control, one intent per run,
gaps) let through; the vehicle checks are tested against the simulator (``tests/service``).

Emissions are the intents the gate returns (one per acted run); the failsafe's hovers are
kept apart (:attr:`ServiceRun.failsafes`): they answer lost tracking, not a gesture.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from contract.payload import encode_frame
from recogniser.config import RecogniserConfig
from recogniser.joints import JOINTS
from recogniser.model import BehaviourModel
from recogniser.streaming import DecisionMaker
from recogniser.track import JointTrack
from recogniser.types import TAKE_OFF, Decision
from service.hub import StreamHub
from service.runtime import TICK_S
from service.safety import SafetyGate, SafetySettings
from service.types import DroneState

from .scoring import Emission

USER = "person"
# Positions in the field frame too: the gate aims and checks in it (service.frames); a state
# with only the autopilot's local position refuses every summon and circle (no position).
AIRBORNE = DroneState(
    connected=True,
    armed=True,
    in_air=True,
    position_ned=(8.0, 0.0, -3.0),
    field_ned=(8.0, 0.0, -3.0),
    health_ok=True,
)
GROUNDED = DroneState(
    connected=True, position_ned=(8.0, 0.0, 0.0), field_ned=(8.0, 0.0, 0.0), health_ok=True
)


def stand_in(behaviour: str) -> DroneState:
    """The stand-in drone's state for a decision of ``behaviour`` (module docstring)."""
    return GROUNDED if behaviour == TAKE_OFF else AIRBORNE


@dataclass
class ServiceRun:
    """What the service did with one recording."""

    emissions: list[Emission] = field(default_factory=list)
    decisions: list[Decision] = field(default_factory=list)
    failsafes: list[tuple[float, str]] = field(default_factory=list)
    refusals: dict[str, int] = field(default_factory=dict)
    frames_rejected: int = 0


def canonical_frames(track: JointTrack) -> np.ndarray:
    """The track's frames ``(T, len(JOINTS), 3)`` in canonical order, NaN where not sent."""
    frames = np.full((track.n_frames, len(JOINTS), 3), np.nan)
    for k, name in enumerate(track.joint_names):
        if name in JOINTS:
            frames[:, JOINTS.index(name)] = track.positions[:, k]
    return frames


def payloads(track: JointTrack) -> list[bytes]:
    """The track's frames as a tracker sends them (:func:`contract.payload.encode_frame`)."""
    return [
        encode_frame(float(time), frame)
        for time, frame in zip(track.times, canonical_frames(track), strict=True)
    ]


def run_service(
    track: JointTrack,
    model: BehaviourModel,
    config: RecogniserConfig,
    streams: Callable[[], DecisionMaker] | None = None,
    settings: SafetySettings | None = None,
    encoded: list[bytes] | None = None,
) -> ServiceRun:
    """Play ``track`` through a hub and a gate (module docstring); ``encoded`` are its
    :func:`payloads`, if already made (a replay sends the same bytes many times)."""
    arrival = [float(track.times[0])]  # the receive clock: each frame arrives at its time
    hub = StreamHub(model, config, streams=streams, clock=lambda: arrival[0])
    gate = SafetyGate(settings or SafetySettings(gesture_control=True, max_gap_s=config.max_gap))
    gate.enable(True)
    gate.take_control(USER)
    run = ServiceRun()
    encoded = encoded if encoded is not None else payloads(track)
    last_frame = -np.inf
    next_tick = float(track.times[0]) + TICK_S
    for time, payload in zip(track.times, encoded, strict=True):
        time = float(time)
        while next_tick <= time:  # the service's tick while no frame came
            _tick(gate, run, next_tick, next_tick - last_frame)
            next_tick += TICK_S
        arrival[0] = time
        decision = hub.ingest(USER, payload)
        last_frame = time
        if decision is None:
            continue
        run.decisions.append(decision)
        intent = gate.on_decision(USER, decision, time, stand_in(decision.behaviour))
        if intent is not None:
            run.emissions.append(Emission(time, intent.action.value))
    run.refusals = {str(k): v for k, v in gate.counters.items()}
    run.frames_rejected = hub.metrics.frames_rejected
    return run


def _tick(gate: SafetyGate, run: ServiceRun, now: float, silence: float) -> None:
    intent = gate.on_tick(now, {USER: silence}, AIRBORNE)
    if intent is not None:
        run.failsafes.append((now, intent.reason))


def service_producer(
    model: BehaviourModel,
    config: RecogniserConfig,
    streams: Callable[[], DecisionMaker] | None = None,
) -> Callable[[JointTrack], tuple[list[Emission], list[Decision]]]:
    """:func:`run_service` as a producer for :func:`evaluation.mimes.evaluate`."""

    def produce(track: JointTrack) -> tuple[list[Emission], list[Decision]]:
        run = run_service(track, model, config, streams)
        produce.failsafes += len(run.failsafes)  # type: ignore[attr-defined]
        return run.emissions, run.decisions

    produce.failsafes = 0  # type: ignore[attr-defined]
    return produce
