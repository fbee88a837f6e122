"""Zenoh in and out: joint frames to the hub, decisions published, current behaviour queried.

Nothing a peer sends can raise out of a callback (Zenoh's threads): a payload over
:data:`~contract.payload.MAX_FRAME_BYTES` is counted and dropped by its size alone, before it
is copied out of Zenoh or parsed; a bad key or payload is counted by the hub; anything else
that goes wrong in a callback is logged and counted in :attr:`ZenohBridge.callback_errors`.

Following zenoh-python's examples: the session and its declarations live in a ``with``
block (a process exiting with a callback subscriber still declared hangs), and the config
is set by path. Tests and single-machine runs use explicit loopback endpoints with
multicast scouting off.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Callable
from contextlib import ExitStack

import zenoh

from contract import keys
from contract.payload import MAX_FRAME_BYTES, decision_to_dict
from recogniser.types import Decision

from .hub import StreamHub

log = logging.getLogger(__name__)

DecisionCallback = Callable[[str, Decision, tuple[float, float, float] | None], None]
"""Called on Zenoh's thread with the user, their decision and their tracked position."""
PayloadCallback = Callable[[str, bytes], None]
"""Called on Zenoh's thread with a user and the payload of one of their samples."""


class ZenohBridge:
    """Declares the subscriber, publisher side and queryable for a :class:`StreamHub`.

    ``on_decision`` is called for every decision (after it is published), ``on_stop`` for
    any put on :data:`contract.keys.STOP`, ``on_frame`` for every joint frame of a valid
    user once the hub has taken it (the console's skeletons), ``on_view`` for every sample
    on ``pantomime/<user>/view`` (a tracker's annotated frame). The last two must return
    at once: they run on the path of every frame.
    """

    def __init__(
        self,
        hub: StreamHub,
        config: zenoh.Config,
        on_decision: DecisionCallback | None = None,
        on_stop: Callable[[str], None] | None = None,
        on_frame: PayloadCallback | None = None,
        on_view: PayloadCallback | None = None,
    ):
        self.hub = hub
        self.config = config
        self.on_decision = on_decision
        self.on_stop = on_stop
        self.on_frame = on_frame
        self.on_view = on_view
        self._stack = ExitStack()
        self.session: zenoh.Session | None = None
        self.callback_errors = 0

    def __enter__(self) -> ZenohBridge:
        self.session = self._stack.enter_context(zenoh.open(self.config))
        self._stack.enter_context(self.session.declare_subscriber(keys.ALL_JOINTS, self._on_joints))
        self._stack.enter_context(self.session.declare_subscriber(keys.STOP, self._on_stop))
        if self.on_view is not None:
            self._stack.enter_context(
                self.session.declare_subscriber(keys.ALL_VIEWS, self._on_view)
            )
        self._stack.enter_context(
            self.session.declare_queryable(keys.ALL_BEHAVIOURS, self._on_query)
        )
        return self

    def __exit__(self, *exc) -> None:
        self._stack.close()
        self.session = None

    def _on_joints(self, sample: zenoh.Sample) -> None:
        try:
            self._joints(sample)
        except Exception:  # a bug here must not kill Zenoh's callback thread
            self.callback_errors += 1
            log.exception("zenoh: joint frame on %s", str(sample.key_expr)[:100])

    def _joints(self, sample: zenoh.Sample) -> None:
        key = str(sample.key_expr)
        user = keys.user_of(key)
        if user is None:
            self.hub.reject_key(key)
            return
        size = len(sample.payload)
        if size > MAX_FRAME_BYTES:  # by its size alone: never copied out, never parsed
            self.hub.reject_oversized(key, size)
            return
        payload = sample.payload.to_bytes()
        decision = self.hub.ingest(user, payload)
        if self.on_frame is not None:
            self.on_frame(user, payload)
        if decision is None or self.session is None:
            return
        user_ned = self.hub.user_position(user)
        self.session.put(
            keys.behaviour(user), json.dumps(decision_to_dict(user, decision, user_ned))
        )
        if self.on_decision is not None:
            self.on_decision(user, decision, user_ned)

    def _on_view(self, sample: zenoh.Sample) -> None:
        try:
            user = keys.user_of(str(sample.key_expr))
            if user is None or self.on_view is None:
                return
            if len(sample.payload) > keys.MAX_VIEW_BYTES:  # by size, before it is copied
                self.on_view(user, b"")  # counted there as a bad view, nothing kept
                return
            self.on_view(user, sample.payload.to_bytes())
        except Exception:
            self.callback_errors += 1
            log.exception("zenoh: view on %s", str(sample.key_expr)[:100])

    def _on_stop(self, sample: zenoh.Sample) -> None:
        # The payload is never read: any put on the key is a stop.
        try:
            if self.on_stop is not None:
                self.on_stop(f"zenoh {sample.key_expr}")
        except Exception:
            self.callback_errors += 1
            log.exception("zenoh: stop")

    def _on_query(self, query: zenoh.Query) -> None:
        try:
            self._answer(query)
        except Exception:
            self.callback_errors += 1
            log.exception("zenoh: query on %s", str(query.key_expr)[:100])

    def _answer(self, query: zenoh.Query) -> None:
        wanted = keys.user_of(str(query.key_expr))
        users = self.hub.users() if wanted is None else [wanted]
        for user in users:
            decision = self.hub.current(user)
            if decision is not None:
                query.reply(
                    keys.behaviour(user),
                    json.dumps(decision_to_dict(user, decision, self.hub.user_position(user))),
                )
