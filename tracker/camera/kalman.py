"""A constant-velocity Kalman filter for image points (the face box, the hands).

Model (textbook symbols, as filterpy writes them): the state is ``x = [p, p']`` for an
``n``-dimensional position ``p`` (pixels, or pixels and a size), moving at constant velocity
between frames with white-noise acceleration of spectral density ``q``::

    x_t = F x_{t-1} + w,   F = [[I, dt I], [0, I]],
    w ~ N(0, Q),           Q = q [[dt^3/3 I, dt^2/2 I], [dt^2/2 I, dt I]],
    z_t = H x_t + v,       H = [I, 0],   v ~ N(0, R),  R = r I.

``dt`` is taken from the frames' clock, so a dropped frame widens the prediction instead of
being mistaken for slow motion. Pure numpy: no OpenCV, testable without images.
"""

from __future__ import annotations

import numpy as np


class ConstantVelocityKalman:
    """Constant-velocity Kalman filter on an ``n``-dimensional point.

    Parameters
    ----------
    n : int
        Dimension of the measured position.
    q : float or array (n,)
        Acceleration noise spectral density per dimension (units^2 / s^3).
    r : float or array (n,)
        Measurement noise variance per dimension (units^2).
    initial_speed_std : float or array (n,)
        Standard deviation of the velocity at initialisation (units / s).
    """

    def __init__(self, n: int, q, r, initial_speed_std) -> None:
        self.n = int(n)
        self.q = np.broadcast_to(np.asarray(q, float), (self.n,)).copy()
        self.r = np.broadcast_to(np.asarray(r, float), (self.n,)).copy()
        self.initial_speed_std = np.broadcast_to(
            np.asarray(initial_speed_std, float), (self.n,)
        ).copy()
        self.H = np.hstack([np.eye(self.n), np.zeros((self.n, self.n))])
        self.x = np.zeros(2 * self.n)
        self.P = np.eye(2 * self.n)
        self.initialised = False

    @property
    def position(self) -> np.ndarray:
        return self.x[: self.n].copy()

    @property
    def velocity(self) -> np.ndarray:
        return self.x[self.n :].copy()

    @property
    def position_std(self) -> np.ndarray:
        """Standard deviation of the position estimate per dimension."""
        return np.sqrt(np.diag(self.P)[: self.n])

    def initialise(self, z) -> None:
        """Start at measurement ``z`` with zero velocity."""
        z = np.asarray(z, float)
        self.x = np.concatenate([z, np.zeros(self.n)])
        self.P = np.diag(np.concatenate([self.r, self.initial_speed_std**2]))
        self.initialised = True

    def predict(self, dt: float) -> np.ndarray:
        """Advance the state by ``dt`` seconds; return the predicted position."""
        dt = max(float(dt), 0.0)
        n = self.n
        F = np.eye(2 * n)
        F[:n, n:] = dt * np.eye(n)
        q = np.diag(self.q)
        Q = np.block([[dt**3 / 3 * q, dt**2 / 2 * q], [dt**2 / 2 * q, dt * q]])
        self.x = F @ self.x  # x = F x
        self.P = F @ self.P @ F.T + Q  # P = F P F' + Q
        return self.position

    def update(self, z) -> np.ndarray:
        """Correct with measurement ``z``; return the updated position."""
        z = np.asarray(z, float)
        if not self.initialised:
            self.initialise(z)
            return self.position
        H, P = self.H, self.P
        S = H @ P @ H.T + np.diag(self.r)  # S = H P H' + R
        K = np.linalg.solve(S, H @ P).T  # K = P H' S^-1 (S symmetric)
        self.x = self.x + K @ (z - H @ self.x)  # x = x + K (z - H x)
        I_KH = np.eye(2 * self.n) - K @ H
        # Joseph form: P stays symmetric positive definite in long runs.
        self.P = I_KH @ P @ I_KH.T + K @ np.diag(self.r) @ K.T
        return self.position

    def mahalanobis2(self, z) -> float:
        """Squared Mahalanobis distance of ``z`` from the predicted measurement."""
        z = np.asarray(z, float)
        S = self.H @ self.P @ self.H.T + np.diag(self.r)
        e = z - self.H @ self.x
        return float(e @ np.linalg.solve(S, e))
