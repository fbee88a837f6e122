"""The order by safety in which the drone carries out intents (pure, every case)."""

from __future__ import annotations

import pytest

from service.intent_order import RANK, Admission, admit
from service.types import Action, Intent

LAND, STOP, HOVER = (
    Intent(Action.LAND, "rest"),
    Intent(Action.STOP, "zenoh"),
    Intent(Action.HOVER, "safety"),
)
TAKE_OFF, SUMMON = (
    Intent(Action.TAKE_OFF, "alice"),
    Intent(Action.SUMMON, "alice", target_ned=(1, 1, -3)),
)
CIRCLE = Intent(Action.CIRCLE, "alice")


def test_every_action_has_a_rank_and_land_is_the_safest():
    assert set(RANK) == set(Action)
    assert RANK[Action.LAND] > RANK[Action.STOP] > RANK[Action.HOVER] > RANK[Action.SUMMON]
    assert RANK[Action.SUMMON] == RANK[Action.CIRCLE]
    assert RANK[Action.TAKE_OFF] == RANK[Action.HOVER]


def test_a_hover_mimed_during_a_take_off_waits_for_it_a_stop_does_not():
    admission = admit(HOVER, TAKE_OFF, None)
    assert not admission.preempt and not admission.dropped
    assert admit(STOP, TAKE_OFF, None).preempt and admit(LAND, TAKE_OFF, None).preempt


@pytest.mark.parametrize("new", [HOVER, STOP, TAKE_OFF, SUMMON, CIRCLE])
def test_nothing_cancels_a_land(new):
    assert admit(new, LAND, None).dropped == "superseded: a land is under way"
    assert admit(new, None, LAND).dropped == "superseded: a land is waiting"


def test_a_stop_is_replaced_by_nothing_but_a_land():
    for new in (HOVER, TAKE_OFF, SUMMON, CIRCLE):
        assert admit(new, STOP, None).dropped == "superseded: a stop is under way"
        assert admit(new, None, STOP).dropped == "superseded: a stop is waiting"
    assert admit(LAND, STOP, None) == Admission(preempt=True)
    assert admit(LAND, None, STOP).displaced is STOP


@pytest.mark.parametrize("running", [SUMMON, CIRCLE])
def test_a_hover_or_stop_halts_what_moves_the_vehicle_at_once(running):
    for new in (HOVER, STOP, LAND):
        admission = admit(new, running, None)
        assert admission.preempt and not admission.dropped


def test_equal_ranks_queue_and_the_newest_waiting_wins():
    admission = admit(CIRCLE, SUMMON, None)
    assert not admission.preempt and not admission.dropped  # waits for the summon
    admission = admit(SUMMON, CIRCLE, CIRCLE)
    assert admission.displaced is CIRCLE and not admission.preempt


def test_a_waiting_hover_gives_way_to_a_land_but_not_to_a_summon():
    assert admit(LAND, None, HOVER).displaced is HOVER
    assert admit(SUMMON, None, HOVER).dropped == "superseded: a hover is waiting"
    assert admit(SUMMON, HOVER, None) == Admission()  # after it


def test_an_idle_drone_takes_anything():
    for new in (LAND, STOP, HOVER, TAKE_OFF, SUMMON, CIRCLE):
        assert admit(new, None, None) == Admission()
