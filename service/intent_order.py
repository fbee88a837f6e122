"""Which intent the drone carries out: an order by safety and by the user's newest wish.

The drone adapter runs one intent at a time and keeps a short queue of the ones waiting
(at most :data:`QUEUE_LENGTH`). Intents rank by how safe the vehicle is once they are done:

=========  ====  =================================================================
action     rank  why
=========  ====  =================================================================
land       3     on the ground and disarmed: nothing is safer, nothing cancels it
stop       2     braked and holding (an operator's "stop now")
hover      1     braked and holding (a mime, or the failsafe on a lost stream)
take-off   1     a bounded vertical climb that ends holding: a hover mimed during it
                 waits for it (cutting it short would leave the vehicle low), a stop
                 or a land does not
summon,    0     they move the vehicle across the field
circle
=========  ====  =================================================================

A new intent

1. is dropped if a land or a stop is running and it ranks lower (a hover never cancels a
   land, nor does a stop; a stop is replaced by nothing but a land);
2. is dropped if a land or a stop is waiting and it ranks lower (a waiting land is never
   replaced by the stream-loss hover);
3. otherwise joins the queue, and if it ranks higher than the running intent it preempts
   it (a hover or a stop halts a summon at once; a land or a stop does not wait for a
   take-off to finish). Where it joins is **the user's newest wish wins**:

   * a wish to stay (hover, stop, land) replaces every intent waiting before it: the
     person who mimed "summon, circle, hover" wants the drone to stay, not to fly the
     summon and the circle afterwards;
   * a wish to move (take-off, summon, circle) queues behind the ones waiting, so a mime
     made while a manoeuvre is still under way (a 13 s take-off on PX4) is carried out
     after it, in the order mimed; a full queue gives up its oldest wish for the new one.

Every intent dropped or displaced is recorded (``"superseded..."``) and shown on the
console's command log: none is lost silently.
"""

from __future__ import annotations

from dataclasses import dataclass

from .types import Action, Intent

RANK: dict[Action, int] = {
    Action.LAND: 3,
    Action.STOP: 2,
    Action.HOVER: 1,
    Action.TAKE_OFF: 1,
    Action.SUMMON: 0,
    Action.CIRCLE: 0,
}
QUEUE_LENGTH = 3  # intents waiting at most (a mime takes 1.5-3 s: a 13 s take-off holds ~3)
_FINAL = (Action.LAND, Action.STOP)  # running or waiting, they let nothing lower in
_STAY = (Action.LAND, Action.STOP, Action.HOVER)  # they replace the wishes before them


@dataclass(frozen=True)
class Admission:
    """What to do with a new intent.

    ``dropped`` says why the new intent is not kept (``""``: it is); ``displaced`` are the
    waiting intents it replaces (recorded superseded); ``preempt`` whether the running
    intent is cancelled for it. A kept intent goes at the end of the queue, after the
    displaced ones are taken out.
    """

    dropped: str = ""
    displaced: tuple[Intent, ...] = ()
    preempt: bool = False


def admit(new: Intent, running: Intent | None, waiting: tuple[Intent, ...] = ()) -> Admission:
    """Decide where ``new`` goes, given the running intent and the queue (oldest first).

    >>> land, hover = Intent(Action.LAND, "rest"), Intent(Action.HOVER, "safety")
    >>> admit(hover, None, (land,)).dropped
    'superseded: a land is waiting'
    >>> admit(land, Intent(Action.SUMMON, "alice")).preempt
    True
    >>> take_off, circle = Intent(Action.TAKE_OFF, "alice"), Intent(Action.CIRCLE, "alice")
    >>> admit(circle, take_off, (Intent(Action.HOVER, "alice"),)) == Admission()
    True
    """
    rank = RANK[new.action]
    if running is not None and running.action in _FINAL and rank < RANK[running.action]:
        return Admission(dropped=f"superseded: a {running.action.value} is under way")
    for queued in waiting:
        if queued.action in _FINAL and rank < RANK[queued.action]:
            return Admission(dropped=f"superseded: a {queued.action.value} is waiting")
    preempt = running is not None and rank > RANK[running.action]
    if new.action in _STAY:
        return Admission(displaced=tuple(waiting), preempt=preempt)
    overflow = max(0, len(waiting) + 1 - QUEUE_LENGTH)  # a full queue: the oldest give way
    return Admission(displaced=tuple(waiting[:overflow]), preempt=preempt)
