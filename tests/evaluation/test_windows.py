"""Recorded windows replay through the service's path exactly as the live service runs."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from contract.fitted import shipped_rejection
from evaluation import cases, people
from evaluation.cases import Case
from evaluation.service_path import run_service
from evaluation.truth import MimeTruth, NonMimeSpan
from evaluation.windows import Hop, label_candidates, record, replay
from recogniser.observe import Candidate, Hypothesis
from recogniser.types import Reason
from service.library import train


@pytest.fixture(scope="module")
def trained():
    return train()


@pytest.fixture(scope="module")
def recorded(trained):
    model, config = trained
    case = next(cases.scripted(range(3, 4)))
    session = people.mime_session(10_001, n_mimes=3)  # a test seed: nothing is tuned here
    generated = Case("people:10001", session.track, session.mimes, session.non_mimes)
    return [record(c, model, config) for c in (case, generated)]


@pytest.mark.parametrize("threshold", [None, 0.2, 0.99])
def test_a_replay_commands_what_the_live_service_commands(trained, recorded, threshold):
    model, config = trained
    if threshold is not None:
        config = replace(config, rejection_threshold=threshold)
    for recording in recorded:
        live = run_service(recording.case.track, model, config)
        again = replay(recording, model, config, shipped_rejection())
        assert again.emissions == live.emissions
        assert [d.behaviour for d in again.decisions] == [d.behaviour for d in live.decisions]


def test_windows_are_labelled_by_the_stroke_they_see_and_their_leader():
    classes = ("circle", "hover", "land", "summon", "take_off")
    land = MimeTruth("land", 10.0, 11.0, 9.0, 12.5, "hand_right")
    case = Case("one land", None, (land,), (NonMimeSpan("rest", 0.0, 9.0),))  # type: ignore[arg-type]

    def label(now: float, scale: float, leader: str) -> int:
        candidate = Candidate(
            scale,
            Hypothesis.AS_IS,
            "hand_right",
            classes.index(leader),
            np.zeros(5),
            np.zeros(3),
            1.0,
        )
        return int(label_candidates(case, Hop(now, Reason.CLASSIFIED, (candidate,)), classes)[0])

    assert label(11.0, 1.0, "land") == 1  # sees the whole stroke
    assert label(11.0, 1.0, "hover") == 0  # a mime, led by the wrong behaviour
    assert label(10.4, 1.0, "land") == -1  # sees under half the stroke: in its episode
    assert label(11.6, 0.6, "land") == -1  # the retraction
    assert label(5.0, 1.5, "hover") == 0  # everyday motion
    assert label(9.2, 1.5, "hover") == -1  # the preparation
