"""The deployed-path scorer's stand-in drone must never be what refuses a mime."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from evaluation.service_path import run_service
from service.library import train
from tracker.scripted_mime import scripted_session


@pytest.fixture(scope="module")
def trained():
    return train()


def test_every_behaviour_of_a_scripted_session_is_commanded_through_the_stand_in(trained):
    # Before: the stand-in gave only the autopilot's local position, the gate aims in the
    # field frame, so every summon and circle was refused "no position" (and the people
    # evaluation's curve never commanded one).
    track, segments = scripted_session(random_state=0)
    run = run_service(track, *trained)
    assert "no position" not in run.refusals
    assert [e.behaviour for e in run.emissions] == [s.behaviour for s in segments]


def test_a_pause_in_the_recording_is_no_clock_jump(trained):
    # Before: the hub judged the frames' clock against the wall clock, and a recording plays
    # faster than real time, so the first frames after a 3 s pause were rejected as "ahead"
    # and the stream started again (live, a tracker's pause moves both clocks alike).
    track, _ = scripted_session(random_state=0)
    later = np.arange(track.n_frames) > track.n_frames // 2
    paused = replace(track, times=track.times + 3.0 * later)
    assert run_service(paused, *trained).frames_rejected == 0
