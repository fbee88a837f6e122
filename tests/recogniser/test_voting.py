"""The vote: Hanning weights, hysteresis and dwell, pinned on hand-worked numbers."""

import math

import numpy as np
import pytest

from recogniser.pipeline import RecogniserConfig
from recogniser.streaming import DecisionMaker
from recogniser.types import NO_GESTURE
from recogniser.voting import HanningVote

LABELS = ("take_off", "hover", NO_GESTURE)


def one_hot(label: str, p: float = 1.0) -> np.ndarray:
    """An observation with ``p`` on ``label`` and the rest on no gesture."""
    observation = np.zeros(len(LABELS))
    observation[LABELS.index(label)] += p
    observation[-1] += 1.0 - p
    return observation


def test_hanning_weights_are_the_seed_window_without_its_zero_ends():
    vote = HanningVote(LABELS, NO_GESTURE, votes=7)
    # hanning(9)[n] = (1 - cos(2 pi n / 8)) / 2 for n = 1..7
    expected = [(1 - math.cos(math.pi * n / 4)) / 2 for n in range(1, 8)]
    np.testing.assert_allclose(vote.weights, expected, atol=1e-12)
    assert vote.weights[3] == pytest.approx(1.0)  # the middle of the recent past counts most


def test_the_weighted_vote_is_the_weighted_mean_of_the_newest_observations():
    vote = HanningVote(LABELS, NO_GESTURE, votes=3, dwell=10.0)
    # votes = 3: weights hanning(5)[1:-1] = (0.5, 1, 0.5)
    vote.update(0.0, one_hot("take_off"))
    result = vote.update(0.1, one_hot("hover"))
    # two observations: the newest two weights (1, 0.5): take_off 1/1.5, hover 0.5/1.5
    np.testing.assert_allclose(result.weighted, [2 / 3, 1 / 3, 0.0])
    result = vote.update(0.2, one_hot("hover"))
    np.testing.assert_allclose(result.weighted, [0.25, 0.75, 0.0])
    result = vote.update(0.3, one_hot("hover"))  # the take-off observation has left the window
    np.testing.assert_allclose(result.weighted, [0.0, 1.0, 0.0])


def test_a_single_odd_observation_between_still_ones_does_not_switch():
    vote = HanningVote(LABELS, NO_GESTURE, votes=7, dwell=0.0)
    for i in range(7):
        vote.update(i * 0.1, one_hot(NO_GESTURE))
    result = vote.update(0.7, one_hot("take_off"))
    # the newest weight is 0.146 of 4.0 in all: take_off 0.037, far below enter 0.6
    assert result.weighted[0] == pytest.approx((1 - math.cos(math.pi / 4)) / 2 / 4.0)
    assert result.current == NO_GESTURE and result.leader == NO_GESTURE


def test_hysteresis_keeps_a_behaviour_between_the_exit_and_enter_thresholds():
    vote = HanningVote(
        LABELS, NO_GESTURE, votes=1, enter_threshold=0.6, exit_threshold=0.4, dwell=0
    )
    assert vote.update(0.0, one_hot("hover", 0.65)).changed
    assert vote.update(0.1, one_hot("hover", 0.45)).current == "hover"  # below enter, kept
    assert vote.update(0.2, one_hot("hover", 0.41)).current == "hover"
    result = vote.update(0.3, one_hot("hover", 0.39))
    assert result.current == NO_GESTURE and result.changed  # below exit: ended
    # and it does not come back until it reaches the enter threshold again
    assert vote.update(0.4, one_hot("hover", 0.59)).current == NO_GESTURE
    assert vote.update(0.5, one_hot("hover", 0.6)).current == "hover"


def test_dwell_needs_the_leader_to_persist_and_restarts_when_interrupted():
    vote = HanningVote(LABELS, NO_GESTURE, votes=1, dwell=0.3, dwell_by_label={"hover": 1.0})
    assert vote.update(0.0, one_hot("take_off")).current == NO_GESTURE
    assert vote.update(0.2, one_hot("take_off")).current == NO_GESTURE
    assert vote.update(0.3, one_hot("take_off")).current == "take_off"  # 0.3 s led
    vote.reset()
    for t in (0.0, 0.5):
        assert vote.update(t, one_hot("hover")).current == NO_GESTURE
    vote.update(0.6, one_hot(NO_GESTURE))  # an interruption restarts hover's clock
    for t in (0.7, 1.2, 1.6):
        assert vote.update(t, one_hot("hover")).current == NO_GESTURE
    assert vote.update(1.7, one_hot("hover")).current == "hover"  # 1.0 s since 0.7


def test_reset_forgets_history_and_the_current_behaviour():
    vote = HanningVote(LABELS, NO_GESTURE, votes=7, dwell=0.0)
    for i in range(7):
        vote.update(i * 0.1, one_hot("hover"))
    assert vote.current == "hover"
    vote.reset()
    assert vote.current == NO_GESTURE
    result = vote.update(1.0, one_hot("take_off", 0.7))
    np.testing.assert_allclose(result.weighted, one_hot("take_off", 0.7))  # nothing carried


@pytest.mark.parametrize(
    ("kwargs", "problem"),
    [
        ({"votes": 0}, "votes"),
        ({"votes": 3, "enter_threshold": 0.4, "exit_threshold": 0.6}, "exit_threshold"),
        ({"votes": 3, "dwell": -1.0}, "dwell"),
        ({"votes": 3, "dwell": float("nan")}, "dwell"),
    ],
)
def test_bad_vote_settings_are_refused(kwargs, problem):
    with pytest.raises(ValueError, match=problem):
        HanningVote(LABELS, NO_GESTURE, **kwargs)


def test_the_default_stream_votes_with_hysteresis_and_dwell(model):
    """The shipped defaults, as the stream uses them: a lone window never commands, a
    weakening behaviour is kept above the exit threshold, a new one waits its dwell."""
    config = RecogniserConfig()
    vote = DecisionMaker(model, config, ("hand_right", "torso")).vote
    labels = vote.labels

    def observation(label: str, p: float = 1.0) -> np.ndarray:
        o = np.zeros(len(labels))
        o[labels.index(label)] += p
        o[-1] += 1.0 - p
        return o

    t = 0.0
    while t < config.dwell - 1e-6:  # unanimous, but not yet held for the dwell
        assert vote.update(t, observation("take_off")).current == NO_GESTURE
        t += config.hop
    assert vote.update(t, observation("take_off")).current == "take_off"
    assert config.dwell >= 0.2
    t += config.hop
    # a vote of 0.5 (below enter 0.6, above exit 0.4) keeps it
    for _ in range(3 * config.votes):
        vote.update(t, observation("take_off", 0.5))
        t += config.hop
    assert vote.current == "take_off"
    # a single take-off-like window after stillness does not become a command
    vote.reset()
    for _ in range(config.votes):
        vote.update(t, observation(NO_GESTURE))
        t += config.hop
    assert vote.update(t, observation("take_off")).current == NO_GESTURE
    # a still behaviour asks no dwell beyond the vote (a person holds still 0.8 s and waits
    # for the drone, issue 16): a held hand is a hover well within 0.8 s, but not at once
    vote.reset()
    for _ in range(config.votes):
        vote.update(t, observation(NO_GESTURE))
        t += config.hop
    assert config.still_dwell <= 0.3
    start, current = t, NO_GESTURE
    while current == NO_GESTURE and t - start < 0.8:
        current = vote.update(t, observation("hover")).current
        t += config.hop
    assert current == "hover" and t - start > config.hop
