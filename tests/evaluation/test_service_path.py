"""The deployed-path scorer's stand-in drone must never be what refuses a mime."""

from __future__ import annotations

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
