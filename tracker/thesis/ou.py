r"""A mixture of discrete Ornstein-Uhlenbeck processes: the thesis's motion model.

Model (method.md section 4)
---------------------------
Component ``k`` of the mixture (weight ``pi_k``, mean ``mu_k``, covariance ``Sigma_k``,
rate ``g_k``) moves a pose ``x`` (subspace coordinates, :mod:`.mixture`) by one frame as::

    x_t = g_k x_{t-1} + (1 - g_k) mu_k + w,    w ~ N(0, (1 - g_k^2) Sigma_k)

a random walk pulled back towards ``mu_k``. ``N(mu_k, Sigma_k)`` is its stationary law: if
``x_{t-1} ~ N(mu_k, Sigma_k)`` then ``x_t - mu_k = g_k (x_{t-1} - mu_k) + w`` has
covariance ``g_k^2 Sigma_k + (1 - g_k^2) Sigma_k = Sigma_k``. So the GMM fitted to static
poses is the model's long-run pose distribution and ``g_k`` only sets how fast poses move.

Which component moves the pose (the indicator ``k_t``) is our design, as the thesis text we
have does not give it: **sticky switching**. Each frame, with probability ``stay`` the
indicator keeps its value, else it is drawn afresh from the weights ``pi`` (which may give
the same component again). ``stay`` is fitted to how often consecutive training poses keep
their most likely component (:func:`fit_stay`). One parameter, estimable from data, that
lets a particle reach any pose mode after a surprise (a 35 x 35 matrix of rare switches
would be mostly noise).

At another frame period ``dt`` than the training one ``T``, ``g_k^(dt/T)`` and
``stay^(dt/T)`` give the same continuous-time process (``g = exp(-theta T)``).

Maximum likelihood rate (derivation)
------------------------------------
Given pairs of consecutive poses ``(x_{i,t-1}, x_{i,t})`` with weights ``r_i`` (the GMM's
responsibility of component k for the earlier pose), centre them on the component,
``a_i = x_{i,t-1} - mu``, ``b_i = x_{i,t} - mu``, and write ``n = sum r_i``, ``d`` the
dimension and, with the Mahalanobis inner product of ``Sigma^-1``::

    A = sum r_i a_i' Sigma^-1 a_i,  B = sum r_i b_i' Sigma^-1 b_i,  C = sum r_i a_i' Sigma^-1 b_i.

Since ``b_i - g a_i ~ N(0, (1 - g^2) Sigma)``, the log-likelihood is, up to a constant::

    L(g) = -(n d / 2) log(1 - g^2) - (B - 2 g C + g^2 A) / (2 (1 - g^2)).

Its derivative, multiplied by ``2 (1 - g^2)^2 > 0``, is
``2 n d g (1 - g^2) - [(2 g A - 2 C)(1 - g^2) + 2 g (B - 2 g C + g^2 A)]``, which expands
to ``2 [-n d g^3 + C g^2 + (n d - A - B) g + C]``. The ML rate is therefore a root of the
cubic::

    n d g^3 - C g^2 - (n d - A - B) g - C = 0.

``L -> -inf`` at ``g -> +-1`` (unless ``b_i = +-a_i`` for every pair), so ``L`` has a
maximum inside ``(-1, 1)`` and it is a root there. The admissible root is the real root in
``(-1, 1)`` with the highest ``L`` (:func:`fit_rate`); the test compares it with a numeric
maximisation of ``L``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

_EDGE = 1e-9


@dataclass(frozen=True)
class OUMixture:
    """The fitted motion model (module docstring).

    Attributes
    ----------
    weights : array (K,)
    means : array (K, d)
    covariances : array (K, d, d)
    rates : array (K,)
        ``g_k`` per training frame period.
    stay : float
        Probability per training frame period that the indicator keeps its component.
    frame_period : float
        Seconds between the training frames the rates and ``stay`` refer to.
    """

    weights: np.ndarray
    means: np.ndarray
    covariances: np.ndarray
    rates: np.ndarray
    stay: float
    frame_period: float

    @property
    def n_components(self) -> int:
        return len(self.weights)

    @property
    def dim(self) -> int:
        return self.means.shape[1]

    def rates_for(self, dt: float) -> np.ndarray:
        """``g_k`` over ``dt`` seconds."""
        return self.rates ** (max(dt, 0.0) / self.frame_period)

    def stay_for(self, dt: float) -> float:
        """The probability of keeping the indicator over ``dt`` seconds."""
        return float(self.stay ** (max(dt, 0.0) / self.frame_period))

    def simulate(
        self, n_steps: int, rng: np.random.Generator, *, component: int | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Draw a chain of ``n_steps`` poses ``(n_steps, d)`` and its indicators.

        The first pose is drawn from its component's stationary law. With ``component``
        the indicator is held at that component (a single OU process), else it switches
        as the model says.
        """
        chol = np.linalg.cholesky(self.covariances)
        k = int(rng.choice(self.n_components, p=self.weights)) if component is None else component
        x = self.means[k] + chol[k] @ rng.standard_normal(self.dim)
        poses = np.empty((n_steps, self.dim))
        labels = np.empty(n_steps, dtype=int)
        for step in range(n_steps):
            if step and component is None and rng.random() >= self.stay:
                k = int(rng.choice(self.n_components, p=self.weights))
            if step:
                g = self.rates[k]
                noise = np.sqrt(1.0 - g * g) * (chol[k] @ rng.standard_normal(self.dim))
                x = g * x + (1.0 - g) * self.means[k] + noise  # x = g x + (1 - g) mu + w
            poses[step], labels[step] = x, k
        return poses, labels


def _statistics(previous, current, mean, covariance, weights):
    a = np.asarray(previous, float) - mean
    b = np.asarray(current, float) - mean
    r = np.ones(len(a)) if weights is None else np.asarray(weights, float)
    precision_a = np.linalg.solve(covariance, a.T).T  # Sigma^-1 a
    precision_b = np.linalg.solve(covariance, b.T).T
    A = float(r @ np.einsum("ij,ij->i", a, precision_a))
    B = float(r @ np.einsum("ij,ij->i", b, precision_b))
    C = float(r @ np.einsum("ij,ij->i", a, precision_b))
    return float(r.sum()) * a.shape[1], A, B, C


def rate_log_likelihood(
    g: float | np.ndarray,
    previous: np.ndarray,
    current: np.ndarray,
    mean: np.ndarray,
    covariance: np.ndarray,
    weights: np.ndarray | None = None,
) -> np.ndarray:
    """``L(g)`` of the module docstring (without its constant), for ``|g| < 1``."""
    nd, A, B, C = _statistics(previous, current, mean, covariance, weights)
    g = np.asarray(g, float)
    one_minus = 1.0 - g * g
    return -0.5 * nd * np.log(one_minus) - (B - 2.0 * g * C + g * g * A) / (2.0 * one_minus)


def rate_cubic(
    previous: np.ndarray,
    current: np.ndarray,
    mean: np.ndarray,
    covariance: np.ndarray,
    weights: np.ndarray | None = None,
) -> np.ndarray:
    """Coefficients (highest power first) of ``n d g^3 - C g^2 - (n d - A - B) g - C``."""
    nd, A, B, C = _statistics(previous, current, mean, covariance, weights)
    return np.array([nd, -C, -(nd - A - B), -C])


def fit_rate(
    previous: np.ndarray,
    current: np.ndarray,
    mean: np.ndarray,
    covariance: np.ndarray,
    weights: np.ndarray | None = None,
) -> float:
    """The maximum likelihood ``g`` of one component from consecutive pose pairs.

    Parameters
    ----------
    previous, current : array (n, d)
        Each pair's earlier and later pose.
    mean, covariance : array (d,), (d, d)
        The component's stationary law (from the GMM).
    weights : array (n,), optional
        Each pair's responsibility for this component (default: all 1).

    Returns
    -------
    float
        The admissible root of the cubic (module docstring) in ``(-1, 1)``.
    """
    if weights is not None and float(np.sum(weights)) <= 0.0:
        raise ValueError("the pairs give this component no weight: its rate is undetermined")
    roots = np.roots(rate_cubic(previous, current, mean, covariance, weights))
    real = roots[np.abs(roots.imag) < 1e-9 * np.maximum(1.0, np.abs(roots))].real
    candidates = real[np.abs(real) < 1.0 - _EDGE]
    if candidates.size == 0:  # b = +-a for every pair: the supremum is at the edge
        candidates = np.array([-(1.0 - _EDGE), 1.0 - _EDGE])
    scores = rate_log_likelihood(candidates, previous, current, mean, covariance, weights)
    return float(candidates[np.argmax(scores)])


def fit_stay(labels_before: np.ndarray, labels_after: np.ndarray, weights: np.ndarray) -> float:
    """``stay`` from the most likely components of consecutive poses.

    Under sticky switching the indicator is the same after a frame with probability
    ``stay + (1 - stay) q``, ``q = sum_k pi_k^2`` (a fresh draw may repeat it); solved for
    ``stay`` from the observed fraction of repeats, clipped to ``[0, 1)``.
    """
    repeats = float(np.mean(np.asarray(labels_before) == np.asarray(labels_after)))
    q = float(np.sum(np.asarray(weights, float) ** 2))
    return float(np.clip((repeats - q) / (1.0 - q), 0.0, 1.0 - 1e-6))
