"""The state estimate the autopilot flies on: truth plus seeded noise.

Model (per NED axis, sampled at the physics step ``dt``)::

    position_estimate = position + b + n_p      b: Ornstein-Uhlenbeck drift (GNSS / EKF wander)
    velocity_estimate = velocity + n_v          n_p, n_v: white noise

``b`` has stationary standard deviation ``drift_std`` and correlation time ``drift_time``.
The controller holds the *estimate* still, so the true vehicle wanders with ``b``: this is
the hover drift PX4 users see (0.25-0.55 m over 5 s measured on PX4 SITL). Attitude and
rates pass through unchanged (an EKF's attitude is far better than its position).
With ``enabled=False`` the estimate is the truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .control import Estimate
from .physics import State


@dataclass(frozen=True)
class NoiseParams:
    """Standard deviations of the estimate's errors (metres, m/s) and the drift's time scale."""

    drift_std_xy: float = 0.25
    drift_std_z: float = 0.08
    drift_time: float = 8.0
    position_std: float = 0.02
    velocity_std: float = 0.04


class Estimator:
    """Turns the true :class:`State` into the :class:`Estimate` the controller sees.

    Parameters
    ----------
    enabled : bool
        Add noise and drift (otherwise a perfect estimate).
    rng : numpy.random.Generator
        The only source of randomness.
    params : NoiseParams, optional
    """

    def __init__(self, enabled: bool, rng: np.random.Generator, params: NoiseParams | None = None):
        self.enabled = enabled
        self.rng = rng
        self.params = params if params is not None else NoiseParams()
        self._drift = [0.0, 0.0, 0.0]
        self._draws = np.empty((0, 9))
        self._next = 0

    def estimate(self, state: State, dt: float) -> Estimate:
        if not self.enabled:
            return Estimate(state.position, state.velocity, state.attitude, state.rates)
        if self._next >= len(self._draws):
            self._draws = self.rng.standard_normal((4096, 9))
            self._next = 0
        n = self._draws[self._next]
        self._next += 1
        p = self.params
        a = math.exp(-dt / p.drift_time)
        root = math.sqrt(1.0 - a * a)
        stds = (p.drift_std_xy, p.drift_std_xy, p.drift_std_z)
        d = self._drift
        for i in range(3):
            d[i] = a * d[i] + stds[i] * root * n[i]
        pos = state.position
        vel = state.velocity
        return Estimate(
            (
                pos[0] + d[0] + p.position_std * n[3],
                pos[1] + d[1] + p.position_std * n[4],
                pos[2] + d[2] + p.position_std * n[5],
            ),
            (
                vel[0] + p.velocity_std * n[6],
                vel[1] + p.velocity_std * n[7],
                vel[2] + p.velocity_std * n[8],
            ),
            state.attitude,
            state.rates,
        )
