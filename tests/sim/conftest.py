"""Fixtures for the simulator tests (the MAVSDK helpers are in :mod:`sim.testing`)."""

from __future__ import annotations

import pytest

from sim.testing import free_udp_port


@pytest.fixture
def port() -> int:
    """A UDP port for this test's vehicle (MAVSDK binds it with ``udpin``)."""
    return free_udp_port()
