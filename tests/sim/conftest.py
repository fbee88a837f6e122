"""Fixtures for the simulator tests (async helpers live in ``sim_helpers``)."""

from __future__ import annotations

import socket

import pytest


@pytest.fixture
def port() -> int:
    """A UDP port nobody is bound to right now (MAVSDK binds it just after)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]
