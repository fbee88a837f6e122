"""Helpers for the simulator tests: free UDP ports and a real MAVSDK ground station."""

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
