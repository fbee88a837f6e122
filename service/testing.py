"""Helpers for running pantomime's parts on loopback: tests, benchmarks and the demo.

Real sockets and sessions only (no mocks): a free port to listen on, a Zenoh endpoint on
it, and polling for a condition that another thread or process will make true.
"""

from __future__ import annotations

import asyncio
import socket
import time
from collections.abc import Callable


def free_tcp_port() -> int:
    """A TCP port on 127.0.0.1 nobody listens on right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def loopback_endpoint() -> str:
    """A Zenoh endpoint ``tcp/127.0.0.1:<free port>`` for one session to listen on."""
    return f"tcp/127.0.0.1:{free_tcp_port()}"


def poll_until(
    predicate: Callable[[], object], seconds: float = 10.0, interval: float = 0.05
) -> bool:
    """True as soon as ``predicate()`` is truthy, False if ``seconds`` pass first."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(interval)
    return bool(predicate())


async def poll_until_async(
    predicate: Callable[[], object], seconds: float = 10.0, interval: float = 0.1
) -> bool:
    """:func:`poll_until` for a coroutine: the event loop runs while it waits."""
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if predicate():
            return True
        await asyncio.sleep(interval)
    return bool(predicate())
