"""Run simulated vehicles on UDP: settings, the stepping loop, and the in-process API.

The loop steps every vehicle in fixed physics steps so that simulated time tracks
``speed x`` wall time (``speed=0``: as fast as the CPU goes), and between steps reads the
vehicles' sockets and streams their telemetry on wall-clock schedules. One thread runs
all vehicles, so a vehicle's physics, autopilot and link never race each other; other
threads touch a vehicle only through :meth:`SimRunner.call` (which takes the lock).

>>> from sim import SimSettings, running
>>> with running(SimSettings(base_port=14600, estimator_ready_s=0.2)) as sim:  # doctest: +SKIP
...     print(sim.connection_urls[0])
udpin://127.0.0.1:14600
"""

from __future__ import annotations

import contextlib
import ipaddress
import logging
import select
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TypeVar

from .flightlog import FlightLog
from .mavlink_link import MavlinkLink
from .physics import QuadrotorParams
from .px4_types import FAILSAFE_ACTIONS, AutopilotConfig
from .vehicle import EARTH_RADIUS, PX4_HOME, SimulatedVehicle, VehicleConfig

log = logging.getLogger(__name__)
T = TypeVar("T")


@dataclass(frozen=True)
class SimSettings:
    """Settings of :func:`main` / :func:`running` (the CLI maps its flags onto these).

    Vehicle ``i`` (0-based) has MAVLink system id ``sysid + i``, sends to
    ``host:base_port + i`` and starts ``3 i`` metres east of PX4's SITL home.
    """

    vehicles: int = 1
    base_port: int = 14540
    host: str = "127.0.0.1"
    bind_base_port: int = 0
    """Local UDP port of vehicle 0 (then +1 each); 0 lets the OS choose."""
    sysid: int = 1
    speed: float = 1.0
    """Simulated seconds per wall second; 0 runs as fast as possible."""
    seed: int = 0
    log: Path | None = None
    log_rate: float = 10.0
    wind: tuple[float, float] = (0.0, 0.0)
    """Mean wind north, east, m/s."""
    wind_gust: float = 0.0
    noise: bool = False
    estimator_ready_s: float = 3.5
    battery: float = 1.0
    battery_capacity_mah: float = 5000.0
    gcs_loss_action: str = "none"
    gcs_loss_timeout_s: float = 10.0
    offboard_loss_action: str = "hold"
    offboard_loss_timeout_s: float = 1.0
    geofence_radius: float | None = None
    geofence_altitude: float | None = None
    geofence_action: str = "hold"
    duration: float | None = None
    """Wall seconds :func:`main` runs for (``None``: until interrupted)."""
    start_height: float | None = None
    """Start every vehicle armed and hovering this many metres above home (``None``: on
    the ground, disarmed)."""
    signing_key: bytes | None = field(default=None, repr=False)
    """MAVLink 2 signing key (32 bytes): sign everything, refuse the unsigned (contract.signing)."""
    autopilot_overrides: dict = field(default_factory=dict)
    """Extra :class:`AutopilotConfig` fields (tests use it for short timers)."""

    def __post_init__(self) -> None:
        if self.vehicles < 1:
            raise ValueError(f"need at least one vehicle, got {self.vehicles}")
        if not 1 <= self.sysid or self.sysid + self.vehicles - 1 > 255:
            raise ValueError(
                f"system ids {self.sysid}..{self.sysid + self.vehicles - 1} exceed 1..255"
            )
        if self.start_height is not None and not 0.5 <= self.start_height <= 100.0:
            raise ValueError(f"start_height must be 0.5..100 m, got {self.start_height}")
        if self.speed < 0:
            raise ValueError(f"speed must be >= 0 (0 = as fast as possible), got {self.speed}")
        if not 1 <= self.base_port <= 65535 - self.vehicles:
            raise ValueError(f"base_port {self.base_port} out of range")
        if self.signing_key is not None and len(self.signing_key) != 32:
            raise ValueError("a MAVLink signing key is 32 bytes")
        for name in ("gcs_loss_action", "offboard_loss_action"):
            if getattr(self, name) not in FAILSAFE_ACTIONS:
                raise ValueError(f"{name} must be one of {FAILSAFE_ACTIONS}")

    @property
    def bind_host(self) -> str:
        """Where the vehicles' own sockets listen: loopback when they talk to this host only
        (nothing else can command them), every interface when they send elsewhere."""
        return "127.0.0.1" if _loopback(self.host) else "0.0.0.0"

    def vehicle_config(self, index: int) -> VehicleConfig:
        lat, lon, alt = PX4_HOME
        lon += (3.0 * index / (EARTH_RADIUS * 0.6777)) * 57.29577951308232  # 3 m east each
        autopilot = AutopilotConfig(
            estimator_ready_s=self.estimator_ready_s,
            gcs_loss_action=self.gcs_loss_action,
            gcs_loss_timeout_s=self.gcs_loss_timeout_s,
            offboard_loss_action=self.offboard_loss_action,
            offboard_loss_timeout_s=self.offboard_loss_timeout_s,
            geofence_radius=self.geofence_radius,
            geofence_altitude=self.geofence_altitude,
            geofence_action=self.geofence_action,
            **self.autopilot_overrides,
        )
        return VehicleConfig(
            noise=self.noise,
            wind=self.wind,
            wind_gust=self.wind_gust,
            seed=self.seed + index,
            origin=(lat, lon, alt),
            battery=self.battery,
            airframe=QuadrotorParams(battery_capacity_mah=self.battery_capacity_mah),
            autopilot=autopilot,
        )


def _loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


class SimRunner:
    """Vehicles, their links and the loop that steps them.

    Parameters
    ----------
    settings : SimSettings

    Attributes
    ----------
    vehicles : list of SimulatedVehicle
    links : list of MavlinkLink
    """

    def __init__(self, settings: SimSettings):
        self.settings = settings
        self.lock = threading.RLock()
        self.vehicles: list[SimulatedVehicle] = []
        self.links: list[MavlinkLink] = []
        self.flight_log = FlightLog(settings.log, settings.log_rate) if settings.log else None
        try:
            for i in range(settings.vehicles):
                vehicle = SimulatedVehicle(settings.vehicle_config(i), link_clock=time.monotonic)
                bind_port = settings.bind_base_port + i if settings.bind_base_port else 0
                link = MavlinkLink(
                    vehicle,
                    (settings.host, settings.base_port + i),
                    sysid=settings.sysid + i,
                    bind=(settings.bind_host, bind_port),
                    signing_key=settings.signing_key,
                )
                if settings.start_height is not None:
                    vehicle.place_in_air(0.0, 0.0, settings.start_height)
                self.vehicles.append(vehicle)
                self.links.append(link)
                if self.flight_log is not None:
                    self.flight_log.attach(vehicle, settings.sysid + i)
        except BaseException:
            self.close()
            raise
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.wall_started = 0.0
        self.lag_resets = 0
        self.loop_errors = 0
        """Exceptions caught around one link's turn of the loop (logged, the loop goes on)."""

    @property
    def connection_urls(self) -> list[str]:
        """What to pass to ``Mavsdk.add_any_connection`` for each vehicle (on loopback when
        the vehicles send to this host, as the service's defaults expect)."""
        host = "127.0.0.1" if self.settings.bind_host == "127.0.0.1" else "0.0.0.0"
        return [f"udpin://{host}:{self.settings.base_port + i}" for i in range(len(self.vehicles))]

    @property
    def sim_time(self) -> float:
        return self.vehicles[0].time

    def call(self, fn: Callable[[], T]) -> T:
        """Run ``fn`` between steps (the safe way to poke a vehicle from another thread)."""
        with self.lock:
            return fn()

    # -- the loop ------------------------------------------------------------------------------

    def run(self, duration: float | None = None) -> None:
        """Step and serve until :meth:`stop` (or ``duration`` wall seconds)."""
        speed = self.settings.speed
        dt = self.vehicles[0].dt
        socks = [link.sock for link in self.links]
        tick = 0.004
        self.wall_started = wall0 = time.monotonic()
        sim0 = self.sim_time
        end = None if duration is None else wall0 + duration
        next_flush = wall0 + 1.0
        while not self._stop.is_set():
            now = time.monotonic()
            if end is not None and now >= end:
                break
            if speed > 0:
                due = sim0 + (now - wall0) * speed - self.sim_time
                steps = int(due / dt)
                if due > 0.25 * max(1.0, speed):  # far behind: do not try to catch up
                    self.lag_resets += 1
                    wall0, sim0 = now, self.sim_time
                    steps = int(0.25 * max(1.0, speed) / dt)
            else:
                steps = 25
            with self.lock:
                for vehicle in self.vehicles:
                    for _ in range(steps):
                        vehicle.step()
                for link in self.links:
                    self._serve(link, now, send=True)
            if speed > 0:
                readable, _, _ = select.select(socks, [], [], tick)
                if readable:
                    with self.lock:
                        now = time.monotonic()
                        for link in self.links:
                            if link.sock in readable:
                                self._serve(link, now, send=False)
            if self.flight_log is not None and now >= next_flush:
                next_flush = now + 1.0
                self.flight_log.flush()

    def _serve(self, link: MavlinkLink, now: float, send: bool) -> None:
        """One link's turn: read what arrived, send what is due. Nothing raised here may end
        the loop (every vehicle would stop answering); the handlers and encoders have their
        own guards, this is the last one."""
        try:
            link.poll(now)
            if send:
                link.send_due(now)
        except Exception:
            self.loop_errors += 1
            if self.loop_errors <= 10:
                log.exception("sim: vehicle %d's link", link.sysid)

    def start(self) -> SimRunner:
        """Run the loop in a daemon thread."""
        self._thread = threading.Thread(target=self.run, name="sim", daemon=True)
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=5.0)
        self.close()

    def close(self) -> None:
        for link in self.links:
            link.close()
        if self.flight_log is not None:
            self.flight_log.close()


@contextlib.contextmanager
def running(settings: SimSettings) -> Iterator[SimRunner]:
    """Start vehicles in a background thread for the duration of a ``with`` block.

    Examples
    --------
    ::

        with running(SimSettings(base_port=14601, speed=4, estimator_ready_s=0.3)) as sim:
            # MAVSDK: await mavsdk.add_any_connection(sim.connection_urls[0])
            ...
    """
    runner = SimRunner(settings)
    runner.start()
    try:
        yield runner
    finally:
        runner.stop()


def main(settings: SimSettings) -> int:
    """Run vehicles in the foreground until interrupted (or ``settings.duration``)."""
    runner = SimRunner(settings)
    for link, url in zip(runner.links, runner.connection_urls, strict=True):
        print(
            f"vehicle sysid {link.sysid}: sending to {settings.host}:{link.peers[0][1]} "
            f"from UDP port {link.local_port}; connect MAVSDK with {url!r}",
            flush=True,
        )
    try:
        runner.run(settings.duration)
    except KeyboardInterrupt:
        pass
    finally:
        runner.close()
    return 0
