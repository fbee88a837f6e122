"""``pantomime serve`` / ``python -m service``: run the service until interrupted.

:func:`serving` is the piece tests and the demo use: the service and its REST server on the
current asyncio loop, yielding the service and the server's base URL.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import logging
import signal
import socket
import sys
from collections.abc import AsyncIterator

import uvicorn
from pydantic import ValidationError

from .api import create_app
from .runtime import Service
from .settings import ServiceSettings, load_settings

log = logging.getLogger(__name__)


class _Server(uvicorn.Server):
    """uvicorn without its signal handlers (the service owns the process's signals)."""

    @contextlib.contextmanager
    def capture_signals(self):
        yield


@contextlib.asynccontextmanager
async def serving(settings: ServiceSettings, **service_args) -> AsyncIterator[tuple[Service, str]]:
    """Run the service and its REST server (``port = 0`` picks a free port)."""
    async with Service(settings, **service_args) as service:
        config = uvicorn.Config(
            create_app(service), host=settings.host, port=settings.port, log_level="warning"
        )
        server = _Server(config)
        task = asyncio.create_task(server.serve())
        while not server.started:
            if task.done():
                task.result()  # raises why the server could not start (port in use...)
            await asyncio.sleep(0.02)
        host, port = server.servers[0].sockets[0].getsockname()[:2]
        try:
            yield service, f"http://{host}:{port}"
        finally:
            server.should_exit = True
            service.end_listeners()  # open event streams end, or the server waits on them
            await task


def console_url(url: str, host: str) -> str:
    """The console's address for a person: a wildcard bind is reached on any address of
    this machine, so name the machine instead of 0.0.0.0."""
    if host in ("0.0.0.0", "::"):
        url = url.replace(f"//{host}:", f"//{socket.gethostname()}:", 1)
    return f"{url}/console/"


async def main(settings: ServiceSettings, stop: asyncio.Event | None = None) -> None:
    """Serve until ``stop`` is set (default: until SIGINT or SIGTERM)."""
    stop = stop if stop is not None else asyncio.Event()
    loop = asyncio.get_running_loop()
    for sig in (signal.SIGINT, signal.SIGTERM):
        with contextlib.suppress(NotImplementedError, RuntimeError):  # not the main thread
            loop.add_signal_handler(sig, stop.set)
    async with serving(settings) as (service, url):
        drone = settings.drone_url or "no vehicle"
        print(f"pantomime service: REST {url} (docs {url}/docs), drone {drone}", flush=True)
        print(f"operator's console: open {console_url(url, settings.host)}", flush=True)
        print(
            f"gesture control {'ON' if service.gate.enabled else 'off'}; "
            f"control token {'set' if settings.token else 'NOT set: control endpoints refuse'}",
            flush=True,
        )
        await stop.wait()
        log.info("stopping")
        # Brake first, then go: the vehicle holds, and lands by its own failsafe once the
        # service is gone (docs/safety.md, "When the service dies")
        print(f"pantomime service: stopping: {await service.brake_before_exit()}", flush=True)


def describe(error: ValidationError) -> str:
    """A settings error on one line, without the values given (they may hold secrets)."""
    problems = []
    for e in error.errors(include_url=False, include_input=False, include_context=False):
        where = ".".join(str(part) for part in e["loc"])
        message = str(e["msg"]).removeprefix("Value error, ")
        problems.append(f"{where}: {message}" if where else message)
    return "; ".join(problems)


EXAMPLE = "pantomime serve --zenoh-listen tcp/127.0.0.1:7447 --port 8000"


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", help="TOML settings file (environment PANTOMIME_* overrides)")
    parser.add_argument("--host")
    parser.add_argument("--port", type=int)
    parser.add_argument("--drone-url", help="MAVSDK connection URL, or '' for no vehicle")
    parser.add_argument("--zenoh-listen", action="append", help="e.g. tcp/127.0.0.1:7447")
    parser.add_argument("--zenoh-connect", action="append")
    parser.add_argument("--library", help="'synthetic' or a behaviour recording folder")
    parser.add_argument("--enrolments", help="folder of users' enrolled takes (pantomime enrol)")
    parser.add_argument(
        "--log-level",
        default="INFO",
        choices=("DEBUG", "INFO", "WARNING", "ERROR"),
        help="INFO: every change of behaviour, every intent and drone command (default)",
    )


def run(args: argparse.Namespace) -> int:
    overrides = {
        key: value
        for key, value in {
            "host": args.host,
            "port": args.port,
            "drone_url": args.drone_url,
            "zenoh_listen": args.zenoh_listen,
            "zenoh_connect": args.zenoh_connect,
            "library": args.library,
            "enrolments": args.enrolments,
        }.items()
        if value is not None
    }
    if overrides.get("drone_url") == "":
        overrides["drone_url"] = None
    try:
        settings = load_settings(args.config, **overrides)
    except ValidationError as error:
        print(f"pantomime serve: {describe(error)}", file=sys.stderr)
        return 2
    except (OSError, ValueError) as error:
        print(f"pantomime serve: {error}", file=sys.stderr)
        return 2
    logging.basicConfig(
        level=args.log_level, format="%(asctime)s %(levelname)s %(name)s: %(message)s"
    )
    try:
        asyncio.run(main(settings))
    except KeyboardInterrupt:
        pass
    return 0
