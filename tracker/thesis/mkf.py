"""The Rao-Blackwellised particle filter (mixture Kalman filter) for the OU mixture.

Model
-----
The pose ``s`` (subspace coordinates) moves by the mixture of OU processes of :mod:`.ou`;
a frame's measurement is linear in it::

    y = H s + b + v,    v ~ N(0, R)

(:mod:`.estimator` builds ``H, b, R`` from the subspace and the measured pixels). Given
the sequence of component indicators, the model is linear-Gaussian, so each particle
carries an indicator ``k`` and a Kalman mean and covariance ``(m, P)`` instead of a
sampled pose (Chen & Liu's mixture Kalman filter; the thesis's Rao-Blackwellisation).
One step (:meth:`MixtureKalmanFilter.predict`, :meth:`MixtureKalmanFilter.update`):

1. indicators: keep with probability ``stay``, else draw from the mixture weights;
2. predict with the particle's component::

       m = g m + (1 - g) mu_k            P = g^2 P + (1 - g^2) Sigma_k

3. weight by the predictive likelihood ``N(y; H m + b, S)``, ``S = H P H' + R``;
4. Kalman update::

       K = P H' S^-1       m = m + K (y - H m - b)       P = P - K S K'

5. resample systematically (:mod:`.resampling`) when the effective sample size falls
   below ``resample_below`` times the particle count.

Every operation is vectorised over particles (arrays ``(N, d)`` and ``(N, d, d)``).
"""

from __future__ import annotations

import numpy as np

from .ou import OUMixture
from .resampling import effective_sample_size, normalise_log_weights, systematic_resample

_LOG_2PI = float(np.log(2.0 * np.pi))


def kalman_update(
    means: np.ndarray,
    covariances: np.ndarray,
    y: np.ndarray,
    H: np.ndarray,
    b: np.ndarray,
    R: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Update ``N`` Gaussians ``(N, d)``, ``(N, d, d)`` with one linear measurement ``y (m,)``.

    Returns the updated means and covariances and each Gaussian's log predictive
    likelihood ``log N(y; H m + b, H P H' + R)`` ``(N,)``.
    """
    d = means.shape[1]
    HP = np.matmul(H, covariances)  # (N, m, d)
    S = np.matmul(HP, H.T) + R  # S = H P H' + R
    innovation = y - means @ H.T - b  # e = y - H m - b
    solved = np.linalg.solve(S, np.concatenate([HP, innovation[..., None]], axis=2))
    gain_t, alpha = solved[..., :d], solved[..., d]  # S^-1 H P and S^-1 e
    _, logdet = np.linalg.slogdet(S)
    log_likelihood = -0.5 * (np.einsum("nm,nm->n", innovation, alpha) + logdet + len(y) * _LOG_2PI)
    means = means + np.einsum("nmd,nm->nd", HP, alpha)  # m + P H' S^-1 e
    covariances = covariances - np.matmul(HP.transpose(0, 2, 1), gain_t)  # P - P H' S^-1 H P
    covariances = 0.5 * (covariances + covariances.transpose(0, 2, 1))
    return means, covariances, log_likelihood


def mixture_posterior(
    motion: OUMixture, y: np.ndarray, H: np.ndarray, b: np.ndarray, R: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Mean and covariance of the GMM prior's posterior given one measurement (no dynamics).

    Exact: each component's Kalman update, weighted by ``pi_k N(y; H mu_k + b, S_k)``.
    """
    if len(y) == 0:
        return _moments(motion.weights, motion.means, motion.covariances)
    means, covariances, log_likelihood = kalman_update(motion.means, motion.covariances, y, H, b, R)
    weights = normalise_log_weights(np.log(motion.weights) + log_likelihood)
    return _moments(weights, means, covariances)


def _moments(weights, means, covariances):
    mean = weights @ means
    spread = means - mean
    covariance = np.einsum("n,nij->ij", weights, covariances) + (spread.T * weights) @ spread
    return mean, covariance


class MixtureKalmanFilter:
    """Particles of (indicator, Kalman mean, Kalman covariance) for an :class:`OUMixture`.

    Parameters
    ----------
    motion : OUMixture
    n_particles : int
    rng : numpy.random.Generator
    resample_below : float
        Resample when the effective sample size is below this fraction of the particles.

    Attributes
    ----------
    indicators : array (N,) of int
    means : array (N, d)
    covariances : array (N, d, d)
    log_weights : array (N,)
        Normalised (they sum to one after ``exp``).
    """

    def __init__(
        self,
        motion: OUMixture,
        n_particles: int,
        rng: np.random.Generator,
        *,
        resample_below: float = 0.5,
    ) -> None:
        if n_particles < 1:
            raise ValueError(f"need at least one particle, got {n_particles}")
        self.motion = motion
        self.n_particles = int(n_particles)
        self.rng = rng
        self.resample_below = resample_below
        self._cached_dt: float | None = None
        self._cached: tuple[np.ndarray, float] = (motion.rates, motion.stay)
        self.initialise()

    def initialise(self) -> None:
        """Particles from the prior: indicators from the weights, each at its component's
        stationary law ``N(mu_k, Sigma_k)``, equal weights."""
        motion = self.motion
        self.indicators = self.rng.choice(motion.n_components, self.n_particles, p=motion.weights)
        self.means = motion.means[self.indicators].copy()
        self.covariances = motion.covariances[self.indicators].copy()
        self.log_weights = np.full(self.n_particles, -np.log(self.n_particles))

    def predict(self, dt: float) -> None:
        """Move every particle ``dt`` seconds on (no change for ``dt <= 0``)."""
        if dt <= 0:
            return
        rates, stay = self._transition(dt)
        motion = self.motion
        switch = self.rng.random(self.n_particles) >= stay
        n_switch = int(switch.sum())
        if n_switch:
            self.indicators[switch] = self.rng.choice(
                motion.n_components, n_switch, p=motion.weights
            )
        k = self.indicators
        g = rates[k]
        self.means = g[:, None] * self.means + (1.0 - g)[:, None] * motion.means[k]
        g2 = (g * g)[:, None, None]
        # P = g^2 P + (1 - g^2) Sigma_k
        self.covariances = g2 * self.covariances + (1.0 - g2) * motion.covariances[k]

    def update(self, y: np.ndarray, H: np.ndarray, b: np.ndarray, R: np.ndarray) -> float:
        """Weight, update and maybe resample on a measurement ``y = H s + b + N(0, R)``.

        Returns the log marginal likelihood of ``y`` under the particles' predictions
        (0 for an empty measurement, which changes nothing).
        """
        if len(y) == 0:
            return 0.0
        self.means, self.covariances, log_likelihood = kalman_update(
            self.means, self.covariances, y, H, b, R
        )
        log_weights = self.log_weights + log_likelihood
        peak = float(log_weights.max())
        if not np.isfinite(peak):
            raise FloatingPointError("every particle's measurement likelihood is zero or NaN")
        total = peak + float(np.log(np.exp(log_weights - peak).sum()))
        self.log_weights = log_weights - total
        weights = np.exp(self.log_weights)
        if effective_sample_size(weights) < self.resample_below * self.n_particles:
            self._resample(weights)
        return total

    def estimate(self) -> tuple[np.ndarray, np.ndarray]:
        """The posterior mixture's mean ``(d,)`` and covariance ``(d, d)``."""
        return _moments(np.exp(self.log_weights), self.means, self.covariances)

    def _resample(self, weights: np.ndarray) -> None:
        keep = systematic_resample(weights, self.rng)
        self.indicators = self.indicators[keep]
        self.means = self.means[keep]
        self.covariances = self.covariances[keep]
        self.log_weights = np.full(self.n_particles, -np.log(self.n_particles))

    def _transition(self, dt: float) -> tuple[np.ndarray, float]:
        if dt != self._cached_dt:
            self._cached_dt = dt
            self._cached = (self.motion.rates_for(dt), self.motion.stay_for(dt))
        return self._cached
