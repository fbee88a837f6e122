"""The scorer on hand-built emission lists: hits, wrong behaviours, misses, the window's
edges, extras around mimes, false motion apart from false hovers."""

from __future__ import annotations

import pytest

from evaluation.scoring import (
    UNLABELLED,
    Emission,
    MatchWindow,
    Outcome,
    Summary,
    score_recording,
)
from evaluation.truth import MimeTruth, NonMimeSpan

# A take-off stroke from 10 to 12 s, its episode 9-13 s; waving hello before, walking after.
TAKE_OFF = MimeTruth("take_off", 10.0, 12.0, 9.0, 13.0, "hand_right")
SUMMON = MimeTruth("summon", 20.0, 21.0, 19.0, 21.5, "hand_left")
SPANS = (NonMimeSpan("wave hello", 0.0, 9.0), NonMimeSpan("walk", 13.0, 19.0))


def outcome(emissions, mime=TAKE_OFF, **kwargs):
    [result] = score_recording(emissions, [mime], SPANS, **kwargs).mimes
    return result


def test_the_right_behaviour_in_the_window_is_a_hit_with_its_latency():
    result = outcome([Emission(12.4, "take_off")])
    assert result.outcome is Outcome.HIT
    assert result.latency == pytest.approx(0.4)
    assert outcome([Emission(11.0, "take_off")]).latency == pytest.approx(-1.0)  # mid-stroke


def test_another_behaviour_in_the_window_is_wrong_and_nothing_is_missed():
    wrong = outcome([Emission(11.5, "land")])
    assert wrong.outcome is Outcome.WRONG
    assert wrong.emission == Emission(11.5, "land")
    assert wrong.latency is None
    assert outcome([]).outcome is Outcome.MISSED


def test_a_right_behaviour_after_a_wrong_one_is_still_a_hit_and_the_wrong_one_an_extra():
    result = outcome([Emission(10.5, "hover"), Emission(11.8, "take_off")])
    assert result.outcome is Outcome.HIT
    assert result.extras == (Emission(10.5, "hover"),)


@pytest.mark.parametrize(
    ("time", "expected"),
    [
        (10.0, Outcome.HIT),  # the stroke's first moment
        (13.0, Outcome.HIT),  # stroke end + 1.0 s exactly
        (13.0001, Outcome.MISSED),
        (9.9999, Outcome.MISSED),  # during the preparation: too early
    ],
)
def test_the_matching_window_includes_both_edges_and_nothing_beyond(time, expected):
    assert outcome([Emission(time, "take_off")]).outcome is expected


def test_the_window_can_be_widened():
    window = MatchWindow(before=0.5, after=2.0)
    assert outcome([Emission(9.6, "take_off")], window=window).outcome is Outcome.HIT
    assert outcome([Emission(13.9, "take_off")], window=window).outcome is Outcome.HIT


def test_emissions_outside_the_window_but_in_the_episode_are_extras_not_false_commands():
    score = score_recording([Emission(9.5, "hover")], [TAKE_OFF], SPANS)
    [result] = score.mimes
    assert result.outcome is Outcome.MISSED
    assert result.extras == (Emission(9.5, "hover"),)
    assert score.false_commands == ()


def test_false_motion_and_false_hover_are_counted_apart_per_hour_of_non_mime_motion():
    emissions = [
        Emission(3.0, "hover"),  # waving read as hover
        Emission(5.0, "summon"),  # waving read as summon
        Emission(15.0, "circle"),  # walking
        Emission(11.0, "take_off"),  # the mime
    ]
    score = score_recording(emissions, [TAKE_OFF], SPANS)
    assert [(f.span, f.emission.behaviour) for f in score.false_commands] == [
        ("wave hello", "hover"),
        ("wave hello", "summon"),
        ("walk", "circle"),
    ]
    summary = Summary.of([score])
    assert (summary.false_motion, summary.false_hover) == (2, 1)
    assert summary.exposure == pytest.approx(15.0)  # the spans: 9 s + 6 s
    assert summary.false_motion_per_hour == pytest.approx(2 * 3600 / 15)
    assert summary.false_hover_per_hour == pytest.approx(3600 / 15)


def test_an_emission_matches_one_mime_only_and_each_mime_its_own_behaviour():
    close = MimeTruth("take_off", 12.5, 13.0, 12.2, 14.0)
    score = score_recording([Emission(12.8, "take_off")], [TAKE_OFF, close])
    assert [r.outcome for r in score.mimes] == [Outcome.HIT, Outcome.MISSED]

    score = score_recording(
        [Emission(12.0, "take_off"), Emission(20.5, "summon")], [SUMMON, TAKE_OFF], SPANS
    )
    assert [r.outcome for r in score.mimes] == [Outcome.HIT, Outcome.HIT]


def test_plain_time_behaviour_pairs_score_like_emissions():
    assert outcome([(12.4, "take_off")]).outcome is Outcome.HIT


def test_emissions_in_no_labelled_time_are_false_commands_too():
    score = score_recording([Emission(100.0, "land")], [TAKE_OFF], SPANS)
    assert [(f.span, f.emission.behaviour) for f in score.false_commands] == [(UNLABELLED, "land")]


def test_real_data_passes_its_own_exposure():
    score = score_recording([], [], [NonMimeSpan("G4 Goggles", 0.0, 600.0)], exposure=420.0)
    assert Summary.of([score]).hours == pytest.approx(420.0 / 3600)


def test_summary_totals_recall_wrong_missed_and_median_latency():
    scores = [
        score_recording([Emission(12.5, "take_off")], [TAKE_OFF]),
        score_recording([Emission(12.1, "take_off")], [TAKE_OFF]),
        score_recording([Emission(12.0, "land")], [TAKE_OFF]),
        score_recording([Emission(21.9, "summon")], [SUMMON]),
        score_recording([], [SUMMON]),
    ]
    summary = Summary.of(scores)
    assert (summary.mimes, summary.hits, summary.wrong, summary.missed) == (5, 3, 1, 1)
    assert summary.recall == pytest.approx(0.6)
    assert summary.median_latency == pytest.approx(0.5)
    assert summary.per_behaviour == {"summon": (1, 2), "take_off": (2, 3)}
    assert summary.stroke_seconds == {"hit": (2.0, 2.0, 1.0), "wrong": (2.0,), "missed": (1.0,)}


def test_intervals_say_how_loosely_a_small_sample_knows_a_number():
    none_in_six_minutes = Summary(exposure=360.0)
    # No event in 0.1 h: the rate is 0 but could be up to -ln(0.025) / 0.1 = 36.9 an hour.
    assert none_in_six_minutes.rate_upper(0) == pytest.approx(36.89, abs=0.01)
    low, high = Summary(mimes=10, hits=5).recall_interval()
    assert low == pytest.approx(0.2366, abs=1e-3) and high == pytest.approx(0.7634, abs=1e-3)


def test_ground_truth_must_be_ordered():
    with pytest.raises(ValueError, match="episode_start <= start"):
        MimeTruth("land", 5.0, 4.0, 3.0, 6.0)
    with pytest.raises(ValueError, match="ends before it starts"):
        NonMimeSpan("walk", 2.0, 1.0)
