"""Ground truth derived from real data, padding of short takes, and the harness's wiring."""

from __future__ import annotations

import numpy as np
import pytest

from evaluation import cases
from evaluation.mimes import Source, evaluate, offline_emissions, table
from evaluation.real_mimes import _longest_run, real_mimes
from evaluation.scoring import Emission, Outcome
from evaluation.splits import Part
from recogniser.pipeline import RecogniserConfig
from recogniser.types import NO_GESTURE
from service.library import train
from tracker.importers import load_msr_action3d


@pytest.mark.parametrize("take", ["s03_e01", "s04_e01"])
def test_a_real_circle_takes_its_stroke_from_the_moving_right_hand(shared_data, take):
    track = load_msr_action3d(shared_data / f"MSRAction3D/a09_{take}_skeleton3D.txt")

    hand, start, end = cases.stroke_of(track)

    assert hand == "hand_right"
    assert track.times[0] < start < end < track.times[-1]
    assert 1.2 < end - start < track.duration - 0.6  # most of raising and lowering left out
    # The whole loop is in it, though s04's big frontal circle passes near the resting hand.
    height = track.joint(hand)[:, 1] - track.joint("torso")[:, 1]
    inside = (track.times >= start) & (track.times <= end)
    assert height[inside].max() > 0.5
    assert height[~inside].max() < height[inside].min() + 0.15


def test_short_takes_are_padded_by_holding_their_first_and_last_frames(shared_data):
    take = load_msr_action3d(shared_data / "MSRAction3D/a05_s01_e01_skeleton3D.txt")

    padded = cases.pad(take)

    extra = padded.n_frames - take.n_frames
    assert extra == 2 * 23  # 1.5 s at 15 fps, rounded up to whole frames
    assert padded.times[0] == pytest.approx(take.times[0] - 23 / 15)
    assert padded.times[-1] == pytest.approx(take.times[-1] + 23 / 15)
    assert np.array_equal(
        padded.positions[: extra // 2], np.repeat(take.positions[:1], extra // 2, 0)
    )
    case = cases.real_non_mime("a05", take, padded=True)
    assert case.exposure == pytest.approx(take.duration)  # padding is not exposure
    assert case.non_mimes[-1].start == padded.times[0]


def test_the_test_part_holds_nine_real_circles_and_the_come_here_is_a_left_handed_summon(
    shared_data,
):
    circles = list(cases.msr_action3d(shared_data, Part.TEST, circles=True))
    assert len(circles) == 9
    assert all(c.mimes[0].behaviour == "circle" for c in circles)
    assert {c.track.subject for c in circles} == {"s03", "s04", "s05"}

    [comehere] = cases.labanotation(shared_data, comehere=True)
    [summon] = comehere.mimes
    assert (summon.behaviour, summon.hand) == ("summon", "hand_left")
    start = comehere.track.times[0] + cases.PAD_SECONDS
    # The left hand is raised from 0.6 s to 5.0 s, beckoning from 1.1 s to 4.6 s.
    assert summon.start - start == pytest.approx(0.8, abs=0.2)
    assert summon.end - start == pytest.approx(4.8, abs=0.2)


def test_utkinect_spans_come_from_the_labels_and_gaps_are_not_exposure(shared_data):
    [first, *_] = cases.utkinect(shared_data, Part.TUNING)
    spans = sorted(first.non_mimes, key=lambda s: s.start)
    assert [s.label for s in spans[:3]] == [cases.BETWEEN, "walk", cases.BETWEEN]
    assert spans[1].start == pytest.approx(252 / 30)
    assert spans[0].start == first.track.times[0] and spans[-1].end == first.track.times[-1]
    covered = sum(s.duration for s in spans)
    assert covered == pytest.approx(first.track.duration, abs=2.0)  # push and pull overlap
    assert first.exposure <= first.track.duration


def test_an_oracle_scores_perfectly_through_the_harness():
    source = Source("people", "tuning", "seeds 0-1", lambda: cases.generated_mimes(Part.TUNING, 2))
    truth = {c.track.source: c.mimes for c in source.cases()}

    def oracle(track):
        return [Emission(m.end + 0.2, m.behaviour) for m in truth[track.source]], []

    result = evaluate(source, oracle)

    assert (result.summary.mimes, result.summary.hits) == (10, 10)
    assert result.summary.median_latency == pytest.approx(0.2)
    assert result.summary.false_motion == result.summary.false_hover == 0
    assert "10/10 (100.0 %, 72-100)" in table([result])


def test_the_offline_stream_is_scored_from_its_changes_of_decision():
    model, config = train()
    produce = offline_emissions(model, config)
    [case] = cases.generated_mimes(Part.TUNING, 1)

    emissions, decisions = produce(case.track)
    source = Source("one", "tuning", "seed 0", lambda: [case])
    result = evaluate(source, produce)

    changes = [d for d in decisions if d.changed and d.behaviour != NO_GESTURE]
    assert [(e.time, e.behaviour) for e in emissions] == [(d.time, d.behaviour) for d in changes]
    summary = result.summary
    assert summary.mimes == 5 == summary.hits + summary.wrong + summary.missed
    assert sum(result.why_missed.values()) == summary.wrong + summary.missed
    assert all(k.split(":")[0].split()[-1] in ("missed", "wrong") for k in result.why_missed)
    assert Outcome.HIT.value == "hit"


def test_real_mimes_are_described_by_part_with_the_streams_own_measures(shared_data):
    rows = real_mimes(shared_data, RecogniserConfig())

    assert [r.part for r in rows].count("tuning") == 6
    assert [r.part for r in rows].count("test") == 10  # 9 circles and the come-here
    for row in rows:
        assert 0.0 <= row.raised_in_stroke <= 1.0
        assert row.longest_raised <= row.stroke + 0.5
        assert row.peak_speed > 0.5  # real strokes move
    assert sum(r.plane == "frontal" for r in rows if r.name.startswith("a09")) >= 12


def test_longest_run_measures_seconds_between_first_and_last_frame_of_a_run():
    times = np.arange(10) * 0.1
    mask = np.array([1, 1, 0, 1, 1, 1, 1, 0, 1, 1], bool)
    assert _longest_run(times, mask) == pytest.approx(0.3)
    assert _longest_run(times, np.ones(10, bool)) == pytest.approx(0.9)
    assert _longest_run(times, np.zeros(10, bool)) == 0.0
