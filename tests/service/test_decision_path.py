"""The deployed decision path, hub -> safety gate, fed frames as a tracker sends them.

Frames go through ``contract.payload.encode_frame`` into ``StreamHub.ingest``; every decision
goes to ``SafetyGate.on_decision`` with gesture control on and the user in control, timed on
the frames' clock (the gate's ``now`` is whatever clock the caller runs on). The drone is a
stand-in that is always in the state a behaviour needs (on the ground for a take-off, in the
air otherwise), so every refusal counted here is the decision path's, not the vehicle's.
"""

from __future__ import annotations

import numpy as np
import pytest

from contract.payload import encode_frame
from evaluation.service_path import AIRBORNE, stand_in
from recogniser.joints import JOINTS
from service.hub import StreamHub
from service.library import train
from service.safety import SafetyGate, SafetySettings
from service.types import Action
from tracker.scripted_mime import scripted_session


@pytest.fixture(scope="module")
def trained():
    return train()


def _fly(trained, track, *, drone=stand_in, tick=False):
    """Feed ``track`` through a hub and a gate (gesture control on, alice in control);
    the intents (time, action) and the gate."""
    hub = StreamHub(*trained)
    gate = SafetyGate(SafetySettings(gesture_control=True))
    gate.take_control("alice")
    intents, failsafes = [], []
    for t, frame in zip(track.times, track.positions, strict=True):
        full = np.full((len(JOINTS), 3), np.nan)
        for name, point in zip(track.joint_names, frame, strict=True):
            full[JOINTS.index(name)] = point
        decision = hub.ingest("alice", encode_frame(float(t), full))
        if decision is not None:
            intent = gate.on_decision("alice", decision, float(t), drone(decision.behaviour))
            if intent is not None:
                intents.append((float(t), intent.action))
        if tick:
            hover = gate.on_tick(float(t), {"alice": 0.0}, AIRBORNE)
            if hover is not None:
                failsafes.append((float(t), hover.reason))
    return intents, failsafes, gate


def test_every_scripted_mime_the_recogniser_decides_becomes_a_command(trained):
    """One confidence and dwell mechanism: the gate adds none of its own, so what the stream
    decides is commanded (before: 93 of 100 here, the gate's 0.8 / 0.2 s refused the rest)."""
    commanded = total = 0
    for seed in range(20):
        track, segments = scripted_session(random_state=seed)
        intents, _, _ = _fly(trained, track)
        total += len(segments)
        pending = list(intents)
        for segment in segments:
            hit = next(
                (
                    i
                    for i, (t, action) in enumerate(pending)
                    if action == segment.behaviour and segment.start <= t <= segment.end + 1.0
                ),
                None,
            )
            if hit is not None:
                commanded += 1
                pending.pop(hit)
        assert not pending, f"seed {seed}: commands that match no mime: {pending}"
    assert commanded == total


def test_lowering_the_arm_with_a_neck_never_sent_does_not_trigger_the_failsafe(trained):
    """A tracker listing a neck it never sends: the person is tracked all along, so the
    lost-tracking failsafe must not hover the drone (and end an orbit) when an arm drops."""
    track, _ = scripted_session(("circle",), random_state=4)
    positions = np.array(track.positions)
    positions[:, track.joint_names.index("neck")] = np.nan
    unsent = type(track)(track.times, positions, track.joint_names)
    intents, failsafes, _ = _fly(trained, unsent, tick=True)
    assert (Action.CIRCLE in [a for _, a in intents]) and failsafes == []
