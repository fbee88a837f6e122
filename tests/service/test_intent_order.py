"""The order by safety in which the drone carries out intents (pure, every case)."""

from __future__ import annotations

import pytest

from service.intent_order import QUEUE_LENGTH, RANK, Admission, admit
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
    admission = admit(HOVER, TAKE_OFF)
    assert not admission.preempt and not admission.dropped
    assert admit(STOP, TAKE_OFF).preempt and admit(LAND, TAKE_OFF).preempt


@pytest.mark.parametrize("new", [HOVER, STOP, TAKE_OFF, SUMMON, CIRCLE])
def test_nothing_cancels_a_land(new):
    assert admit(new, LAND).dropped == "superseded: a land is under way"
    assert admit(new, None, (LAND,)).dropped == "superseded: a land is waiting"
    assert admit(new, SUMMON, (LAND,)).dropped == "superseded: a land is waiting"


def test_a_stop_is_replaced_by_nothing_but_a_land():
    for new in (HOVER, TAKE_OFF, SUMMON, CIRCLE):
        assert admit(new, STOP).dropped == "superseded: a stop is under way"
        assert admit(new, None, (STOP,)).dropped == "superseded: a stop is waiting"
    assert admit(LAND, STOP) == Admission(preempt=True)
    assert admit(LAND, None, (STOP,)).displaced == (STOP,)


@pytest.mark.parametrize("running", [SUMMON, CIRCLE])
def test_a_hover_or_stop_halts_what_moves_the_vehicle_at_once(running):
    for new in (HOVER, STOP, LAND):
        admission = admit(new, running)
        assert admission.preempt and not admission.dropped


def test_mimes_made_during_a_long_take_off_queue_in_the_order_mimed():
    """PX4 took 13.3 s to take off; the hover and the circle mimed meanwhile were both
    dropped or superseded before. Now both wait, in order, and the summon after them."""
    assert admit(HOVER, TAKE_OFF) == Admission()
    assert admit(CIRCLE, TAKE_OFF, (HOVER,)) == Admission()
    assert admit(SUMMON, TAKE_OFF, (HOVER, CIRCLE)) == Admission()


def test_a_full_queue_gives_its_oldest_wish_for_the_newest():
    queue = (HOVER, CIRCLE, SUMMON)[:QUEUE_LENGTH]
    admission = admit(Intent(Action.CIRCLE, "alice"), TAKE_OFF, queue)
    assert not admission.dropped and admission.displaced == queue[:1]


def test_a_wish_to_stay_replaces_the_wishes_to_move_before_it():
    assert admit(HOVER, SUMMON, (CIRCLE, SUMMON)) == Admission(
        displaced=(CIRCLE, SUMMON), preempt=True
    )
    assert admit(LAND, None, (HOVER, SUMMON)).displaced == (HOVER, SUMMON)
    assert admit(STOP, TAKE_OFF, (HOVER,)) == Admission(displaced=(HOVER,), preempt=True)


def test_a_wish_to_move_waits_behind_a_hover_and_runs_after_it():
    assert admit(SUMMON, None, (HOVER,)) == Admission()
    assert admit(SUMMON, HOVER) == Admission()


def test_an_idle_drone_takes_anything():
    for new in (LAND, STOP, HOVER, TAKE_OFF, SUMMON, CIRCLE):
        assert admit(new, None) == Admission()
