"""Helpers for running pantomime's parts on loopback: tests, benchmarks and the demo.

Real sockets and sessions only (no mocks): a free port to listen on, a Zenoh endpoint on
it, polling for a condition that another thread or process will make true, the whole
service on an event loop of its own thread (:func:`service_in_thread`), and the operator's
console in a real headless browser (:func:`console_page`).
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import shutil
import socket
import threading
import time
from collections.abc import AsyncIterator, Callable, Iterator
from pathlib import Path
from typing import Any


def free_tcp_port() -> int:
    """A TCP port on 127.0.0.1 nobody listens on right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def loopback_endpoint() -> str:
    """A Zenoh endpoint ``tcp/127.0.0.1:<free port>`` for one session to listen on."""
    return f"tcp/127.0.0.1:{free_tcp_port()}"


@contextlib.contextmanager
def service_in_thread(**settings_values) -> Iterator[tuple[Any, str]]:
    """The service (a small synthetic library, REST on a free port, Zenoh listening on
    loopback, ``settings_values`` on top) on an event loop of its own thread; yields the
    running service and its URL, and stops it on exit."""
    from contract.fitted import shipped_rejection
    from recogniser.model import BehaviourModel
    from recogniser.pipeline import fit_library
    from recogniser.synthetic_flights import synthetic_behaviours

    from .main import serving
    from .settings import ServiceSettings

    pipeline, config = fit_library(synthetic_behaviours(40, random_state=0))
    model = BehaviourModel.from_pipeline(pipeline).with_rejection(shipped_rejection())
    ready, stop = threading.Event(), threading.Event()
    result: dict = {}

    async def main() -> None:
        values = {"port": 0, "zenoh_listen": [loopback_endpoint()], **settings_values}
        try:
            async with serving(ServiceSettings(**values), model=model, config=config) as (
                service,
                url,
            ):
                result.update(service=service, url=url)
                ready.set()
                while not stop.is_set():
                    await asyncio.sleep(0.05)
        finally:
            ready.set()

    thread = threading.Thread(target=asyncio.run, args=(main(),), daemon=True)
    thread.start()
    if not (ready.wait(60) and "url" in result):
        raise RuntimeError("the service did not start")
    try:
        yield result["service"], result["url"]
    finally:
        stop.set()
        thread.join(30)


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
    for path in CHROMIUM_PATHS:
        if shutil.which(path):
            return path
    return shutil.which("chromium")


@contextlib.asynccontextmanager
async def console_page(
    url: str,
    profile: str | Path,
    viewport: tuple[int, int] = (1440, 1000),
    init_script: str | None = None,
    token: str | None = None,
    wait_for_hello: bool = True,
) -> AsyncIterator[tuple[Any, list[str]]]:
    """The operator's console of the service at ``url`` in a fresh headless Chromium
    (profile folder ``profile``), driven by Playwright; yields the page, once its stream
    has said hello, and the list its console errors and uncaught exceptions go to.

    ``init_script`` runs in the page before its own scripts (a test's instrumentation);
    ``token`` is put in the page's token field first (the service's reads need one);
    ``wait_for_hello=False`` yields the page before its stream has said hello.
    Raises RuntimeError if no Chromium is installed (``make browser``).
    """
    from playwright.async_api import async_playwright

    executable = chromium_executable()
    if executable is None:
        raise RuntimeError("Chromium is not installed: run `make browser`")
    async with async_playwright() as playwright:
        context = await playwright.chromium.launch_persistent_context(
            str(profile),
            executable_path=executable,
            headless=True,
            args=list(CHROMIUM_ARGS),
            viewport={"width": viewport[0], "height": viewport[1]},
        )
        try:
            page = context.pages[0] if context.pages else await context.new_page()
            errors: list[str] = []
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(f"uncaught: {e}"))
            if token is not None:
                await page.add_init_script(
                    f"sessionStorage.setItem('pantomime-token', {json.dumps(token)})"
                )
            if init_script is not None:
                await page.add_init_script(init_script)
            await page.goto(f"{url}/console/")
            if wait_for_hello:
                await page.wait_for_function("() => window.pantomimeConsole?.hellos >= 1")
            yield page, errors
        finally:
            await context.close()
