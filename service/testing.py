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


# Chromium for the console's browser tests and benchmark (Debian's package, never a browser
# downloaded by a test tool: this machine reaches package registries only). Without the
# background-networking flags Chromium keeps calling home, and a closed network refuses it.
CHROMIUM_PATHS = ("/usr/bin/chromium", "/usr/bin/chromium-browser", "/usr/bin/google-chrome")
CHROMIUM_ARGS = (
    "--no-sandbox",  # tests run as root in CI, where Chromium's sandbox refuses to start
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)


def chromium_executable() -> str | None:
    """The installed Chromium (``make browser`` installs Debian's), or None."""
    import shutil

    for path in CHROMIUM_PATHS:
        if shutil.which(path):
            return path
    return shutil.which("chromium")
