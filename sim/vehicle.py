"""One simulated vehicle: airframe + estimator + controller + autopilot, stepped at a fixed rate.

:class:`SimulatedVehicle` owns no clock and no sockets: :meth:`SimulatedVehicle.advance`
integrates a given number of simulated seconds in fixed physics steps (250 Hz by default)
with the autopilot and the position loop at the control rate (50 Hz by default). The UDP
runner (:mod:`sim.runner`) calls it in real time or faster; the behaviour recorder
(:mod:`sim.record`) calls it in-process as fast as it goes.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from .autopilot import Autopilot
from .control import CascadedController, ControllerGains, Estimate
from .physics import Quadrotor, QuadrotorParams, State, Wind, quat_from_euler
from .px4_types import AutopilotConfig
from .sensors import Estimator, NoiseParams

EARTH_RADIUS = 6_378_137.0
"""WGS84 equatorial radius, m (flat-earth conversion near the local origin)."""

PX4_HOME = (47.3977434, 8.5455942, 489.4)
"""PX4 SITL's default home: latitude, longitude (degrees), altitude AMSL (m)."""


@dataclass(frozen=True)
class VehicleConfig:
    """Everything that defines one simulated vehicle.

    Parameters
    ----------
    physics_rate, control_rate : float
        Hz. ``physics_rate`` must be a multiple of ``control_rate``.
    noise : bool
        Estimator noise and drift (:mod:`sim.sensors`).
    wind : tuple of float
        Mean wind north, east (m/s); ``wind_gust`` the gusts' standard deviation.
    seed : int
        Seeds every random draw of this vehicle.
    origin : tuple of float
        Latitude, longitude (degrees), altitude AMSL (m) of the local origin: where the
        vehicle boots, fixed for its whole run (home starts there and then follows the
        vehicle while it is disarmed, as on PX4).
    battery : float
        Initial state of charge 0..1.
    """

    physics_rate: float = 250.0
    control_rate: float = 50.0
    noise: bool = False
    noise_params: NoiseParams = field(default_factory=NoiseParams)
    wind: tuple[float, float] = (0.0, 0.0)
    wind_gust: float = 0.0
    seed: int = 0
    origin: tuple[float, float, float] = PX4_HOME
    battery: float = 1.0
    airframe: QuadrotorParams = field(default_factory=QuadrotorParams)
    gains: ControllerGains = field(default_factory=ControllerGains)
    autopilot: AutopilotConfig = field(default_factory=AutopilotConfig)

    def __post_init__(self) -> None:
        ratio = self.physics_rate / self.control_rate
        if self.control_rate <= 0 or abs(ratio - round(ratio)) > 1e-9 or ratio < 1:
            raise ValueError(
                f"physics_rate ({self.physics_rate}) must be a whole multiple of "
                f"control_rate ({self.control_rate})"
            )
        if not 0.0 <= self.battery <= 1.0:
            raise ValueError(f"battery must be a state of charge in 0..1, got {self.battery}")


class SimulatedVehicle:
    """A quadrotor with its autopilot, advanced in fixed steps.

    Parameters
    ----------
    config : VehicleConfig
    link_clock : callable, optional
        Returns the link time (seconds) the autopilot's link failsafes use; default the
        simulated time (in-process use). The UDP runner passes ``time.monotonic``.

    Examples
    --------
    >>> from sim.px4_types import AutopilotConfig
    >>> vehicle = SimulatedVehicle(VehicleConfig(autopilot=AutopilotConfig(estimator_ready_s=0.1)))
    >>> vehicle.advance(0.2)
    >>> _ = vehicle.autopilot.takeoff(3.0), vehicle.autopilot.arm()
    >>> vehicle.advance(12.0)  # spool-up, climb, hand-over to Hold and the creep, as on PX4
    >>> round(vehicle.state.height, 1)
    3.0
    """

    def __init__(
        self, config: VehicleConfig | None = None, link_clock: Callable[[], float] | None = None
    ):
        self.config = config if config is not None else VehicleConfig()
        c = self.config
        rng = np.random.default_rng(c.seed)
        wind_rng, noise_rng = rng.spawn(2)
        self.dt = 1.0 / c.physics_rate
        self._control_every = round(c.physics_rate / c.control_rate)
        self.quad = Quadrotor(
            c.airframe,
            State(battery_charge=c.battery),
            Wind((c.wind[0], c.wind[1], 0.0), c.wind_gust, rng=wind_rng),
        )
        self.estimator = Estimator(c.noise, noise_rng, c.noise_params)
        self.controller = CascadedController(c.airframe, c.gains)
        self.autopilot = Autopilot(c.autopilot)
        self.link_clock = link_clock
        self.estimate: Estimate = self.estimator.estimate(self.quad.state, self.dt)
        self._steps = 0
        self.listeners: list[Callable[[SimulatedVehicle], None]] = []
        """Called after every control step (flight log, recorder)."""

    @property
    def state(self) -> State:
        """The true state of the airframe."""
        return self.quad.state

    @property
    def time(self) -> float:
        """Simulated seconds since start."""
        return self.quad.state.time

    def place_in_air(self, north: float, east: float, height: float, yaw: float = 0.0) -> None:
        """Start hovering, armed, in HOLD at a point (a scenario's initial condition).

        The airframe gets hover thrust and zero velocity; the autopilot's estimator is
        taken as ready. Used to record behaviours that start in the air (land, hover,
        summon, circle) without flying a takeoff first.
        """
        s = self.quad.state
        s.position = (north, east, -height)
        s.velocity = (0.0, 0.0, 0.0)
        s.attitude = quat_from_euler(0.0, 0.0, yaw)
        s.rates = (0.0, 0.0, 0.0)
        s.thrust = self.config.airframe.weight
        s.on_ground = False
        ap = self.autopilot
        self.estimate = self.estimator.estimate(s, self.dt)
        ap.estimate = self.estimate
        ap.now = max(ap.now, ap.config.estimator_ready_s)
        s.time = max(s.time, ap.config.estimator_ready_s)
        ap.place_in_air()
        self.controller.reset()

    def advance(self, seconds: float) -> None:
        """Integrate ``seconds`` of simulated time (rounded to whole physics steps)."""
        steps = round(seconds / self.dt)
        for _ in range(steps):
            self.step()

    def step(self) -> None:
        """One physics step (and, every ``physics/control`` steps, one control step)."""
        s = self.quad.state
        dt = self.dt
        self.estimate = estimate = self.estimator.estimate(s, dt)
        if self._steps % self._control_every == 0:
            ap = self.autopilot
            link_now = self.link_clock() if self.link_clock is not None else s.time
            setpoint = ap.update(
                s.time, link_now, estimate, s.on_ground, s.battery_charge, -s.position[2]
            )
            if setpoint is None:
                self.controller.idle(spinning=ap.motors == "idle")
            else:
                self.controller.update_position(estimate, setpoint, dt * self._control_every)
            for listener in self.listeners:
                listener(self)
        thrust, torque = self.controller.update_attitude(estimate)
        self.quad.step(thrust, torque, dt)
        self._steps += 1

    # -- geodesy (flat earth around the local origin) ------------------------------------------

    def ned_to_global(self, north: float, east: float, down: float) -> tuple[float, float, float]:
        """Local NED (m) to latitude, longitude (degrees) and altitude AMSL (m)."""
        lat0, lon0, alt0 = self.config.origin
        lat = lat0 + math.degrees(north / EARTH_RADIUS)
        lon = lon0 + math.degrees(east / (EARTH_RADIUS * math.cos(math.radians(lat0))))
        return lat, lon, alt0 - down

    def global_to_ned(self, lat: float, lon: float, alt: float) -> tuple[float, float, float]:
        lat0, lon0, alt0 = self.config.origin
        north = math.radians(lat - lat0) * EARTH_RADIUS
        east = math.radians(lon - lon0) * EARTH_RADIUS * math.cos(math.radians(lat0))
        return north, east, alt0 - alt
