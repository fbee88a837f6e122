"""A software-in-the-loop MAVLink quadrotor that MAVSDK can fly, and its behaviour recordings.

Layers, each usable alone: :mod:`sim.physics` (rigid-body airframe), :mod:`sim.control`
(cascaded controller), :mod:`sim.sensors` (noisy estimate), :mod:`sim.autopilot` (PX4-like
modes, commands, failsafes), :mod:`sim.vehicle` (all of them stepped at a fixed rate),
:mod:`sim.mavlink_link` (MAVLink over UDP), :mod:`sim.runner` (real-time / scaled clock,
:func:`running` for tests, :func:`main`), :mod:`sim.record` (the behaviour library).
"""

from .autopilot import Autopilot
from .px4_types import AutopilotConfig, FlightMode
from .runner import SimRunner, SimSettings, main, running
from .vehicle import SimulatedVehicle, VehicleConfig

__all__ = [
    "Autopilot",
    "AutopilotConfig",
    "FlightMode",
    "SimRunner",
    "SimSettings",
    "SimulatedVehicle",
    "VehicleConfig",
    "main",
    "running",
]
