"""Which intent the drone carries out: an order by safety, pure logic.

The drone adapter runs one intent at a time and keeps at most one waiting. Intents rank by
how safe the vehicle is once they are done:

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
2. is dropped if the waiting intent ranks higher (a waiting land is never replaced by the
   stream-loss hover);
3. otherwise becomes the waiting intent (the one it displaces is superseded), and if it
   ranks higher than the running intent it preempts it (a hover or a stop halts a summon
   at once; a land or a stop does not wait for a take-off to finish).

Equal ranks queue: a circle mimed during a summon runs once the summon has arrived.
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
_FINAL = (Action.LAND, Action.STOP)  # running, they let nothing lower cut in


@dataclass(frozen=True)
class Admission:
    """What to do with a new intent.

    ``dropped`` says why the new intent is not kept (``""``: it is); ``displaced`` is the
    waiting intent it replaces (recorded superseded); ``preempt`` whether the running
    intent is cancelled for it.
    """

    dropped: str = ""
    displaced: Intent | None = None
    preempt: bool = False


def admit(new: Intent, running: Intent | None, waiting: Intent | None) -> Admission:
    """Decide where ``new`` goes, given the running and the waiting intent.

    >>> land, hover = Intent(Action.LAND, "rest"), Intent(Action.HOVER, "safety")
    >>> admit(hover, None, land).dropped
    'superseded: a land is waiting'
    >>> admit(land, Intent(Action.SUMMON, "alice"), None).preempt
    True
    """
    rank = RANK[new.action]
    if running is not None and running.action in _FINAL and rank < RANK[running.action]:
        return Admission(dropped=f"superseded: a {running.action.value} is under way")
    if waiting is not None and rank < RANK[waiting.action]:
        return Admission(dropped=f"superseded: a {waiting.action.value} is waiting")
    preempt = running is not None and rank > RANK[running.action]
    return Admission(displaced=waiting, preempt=preempt)
