"""Test helpers for flying the simulator with the real ``mavsdk`` package.

Used by ``tests/sim`` and meant for other packages' tests too (the service's)::

    from sim import SimSettings, running
    from sim.testing import free_udp_port, ground_station, wait_for

    with running(SimSettings(base_port=free_udp_port(), speed=4, estimator_ready_s=0.5)) as s:
        async def fly():
            async with ground_station(s.connection_urls[0]) as gs:
                await wait_for(gs.telemetry.subscribe_health_all_ok(), bool)
                await gs.action.arm()
        asyncio.run(fly())

``mavsdk`` is imported here only, so the rest of :mod:`sim` runs without it.
"""

from __future__ import annotations

import asyncio
import contextlib
import socket
from collections.abc import AsyncIterator
from dataclasses import dataclass

from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
from mavsdk.asyncio.plugins.action import ActionAsync
from mavsdk.asyncio.plugins.offboard import OffboardAsync
from mavsdk.asyncio.plugins.telemetry import TelemetryAsync


def free_udp_port() -> int:
    """A UDP port nobody is bound to right now (MAVSDK binds it just after)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass
class GroundStation:
    mavsdk: Mavsdk
    system: object
    telemetry: TelemetryAsync
    action: ActionAsync
    offboard: OffboardAsync


@contextlib.asynccontextmanager
async def ground_station(url: str, timeout: float = 10.0) -> AsyncIterator[GroundStation]:
    """A real MAVSDK ground station connected to the first autopilot on ``url``."""
    config = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(config) as mavsdk:
        await mavsdk.add_any_connection(url)
        system = await mavsdk.first_autopilot(timeout)
        assert system is not None, f"no autopilot discovered on {url}"
        yield GroundStation(
            mavsdk, system, TelemetryAsync(system), ActionAsync(system), OffboardAsync(system)
        )


async def wait_for(stream, predicate, timeout: float = 20.0):
    """The first item of an async telemetry stream that satisfies ``predicate``."""

    async def first():
        async for item in stream:
            if predicate(item):
                return item
        raise AssertionError("stream ended")

    return await asyncio.wait_for(first(), timeout)


async def sim_sleep(runner, seconds: float, timeout: float | None = None) -> None:
    """Wait until ``seconds`` of *simulated* time have passed on ``runner`` (a SimRunner).

    Tests wait on the clock the vehicle runs on: a loaded machine makes the simulator drop
    time when it falls behind, so wall-clock sleeps would see less flight than they assume.
    ``timeout`` (wall seconds) defaults to ten times the nominal wall time plus 10 s.
    """
    start = runner.sim_time
    speed = runner.settings.speed or 1.0
    limit = timeout if timeout is not None else 10.0 * seconds / speed + 10.0
    deadline = asyncio.get_running_loop().time() + limit
    while runner.sim_time - start < seconds:
        if asyncio.get_running_loop().time() > deadline:
            raise AssertionError(f"{seconds} simulated s did not pass within {limit:.0f} wall s")
        await asyncio.sleep(0.01)
