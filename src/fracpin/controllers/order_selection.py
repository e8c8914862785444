r"""Online choice of the fractional order: excitation against the noise each order carries.

For each order :math:`\alpha_j` of the bank the selector keeps the
exponentially forgotten information matrix and residual energy

.. math::

    Q_j(t) = \int_0^t e^{-\mu (t-\tau)}\, W_j^T W_j\, d\tau,\qquad
    r_j(t) = \int_0^t e^{-\mu (t-\tau)}\, |W_j\hat\theta - y_j|^2\, d\tau,

with the *a-priori* residual (the estimate before this sample's update),
and its PE measure :math:`\rho_j = \lambda_{\min}(Q_j)`.

Why not the raw :math:`\rho_j`. Sensor noise reaches :math:`W_j` (more for
small orders: see :mod:`fracpin.fractional.prefilter`) and *inflates*
:math:`Q_j` by the noise covariance, so the noisiest order looks the best
excited (UR5 with sensor noise: the bank ran on :math:`\alpha = 0.5` for
97.5 % of the run, with 100 times the error of :math:`\alpha = 1`). With
least squares on an equation :math:`y_j = W_j\theta + \varepsilon_j`, the
estimate's covariance is :math:`\sigma_j^2 Q_j^{-1}`: what matters is the
excitation *relative to the noise variance* :math:`\sigma_j^2` of the
equation. The residual :math:`W_j\hat\theta - y_j = W_j^0\tilde\theta + N_j\hat\theta`
(noise-free part and noise part :math:`N_j` of the regressor) measures it in
torque units, so ``criterion="noise"`` (default) scores each order by

.. math::

    \kappa_j = \lambda_{\min}(Q_j) / r_j,

the information per unit of residual energy, and uses the largest. Without
noise :math:`r_j \approx \tilde\theta^T Q_j \tilde\theta`, so
:math:`\kappa_j` compares how well each order excites the weakest direction
relative to the direction still unknown (orders that excite alike score
alike); with noise, :math:`r_j` tends to :math:`\hat\theta^T E[N_j^T N_j]\hat\theta`,
the noise each order carries. ``criterion="excitation"`` keeps the raw
:math:`\rho_j` (the previous behaviour).

The order in use changes at most once per dwell time, and only to an order
whose score beats the current one by the factor ``hysteresis``. The measure
is a heuristic for the choice only; the adaptation itself uses every sample,
and any switching keeps the composite law stable (see
:mod:`fracpin.controllers.composite`).

Cost. :math:`Q_j` and :math:`r_j` are accumulated from samples taken every
``sample_period`` (2 ms by default: W is low-pass filtered and varies on the
time scale of the trajectory and of :math:`1/\lambda_f`, while :math:`Q_j`
averages over :math:`1/\mu`, about a second), and the scores are refreshed
every ``refresh_period``; between refreshes the last values are reported.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..errors import ParameterError
from ..types import FloatArray
from ..validation import check_choice, positive_scalar

CRITERIA = ("noise", "excitation")


class OrderSelector:
    r"""Choice among the orders of a filter bank by excitation against noise, with a dwell time.

    Args:
        alphas: The orders of the bank.
        dim: Number of parameters (columns of W).
        dt: Control period [s].
        dwell_time: Shortest time between two changes of order [s].
        pe_forgetting: Forgetting rate :math:`\mu` of the information matrices [1/s].
        sample_period: Period at which :math:`W^T W` is accumulated [s].
        refresh_period: Period at which the PE measures are recomputed [s].
        criterion: ``"noise"`` (:math:`\lambda_{\min}(Q_j)/r_j`, needs the residuals)
            or ``"excitation"`` (:math:`\lambda_{\min}(Q_j)`).
        hysteresis: Factor by which a new order's score must beat the current one's (>= 1).

    Attributes:
        pe: :math:`\lambda_{\min}(Q_j)` of every order at the last refresh.
        residual: :math:`r_j` of every order.
        score: The criterion's score of every order at the last refresh.
    """

    def __init__(
        self,
        alphas: Sequence[float],
        dim: int,
        dt: float,
        *,
        dwell_time: float = 0.5,
        pe_forgetting: float = 1.0,
        sample_period: float = 2e-3,
        refresh_period: float = 2e-2,
        criterion: str = "noise",
        hysteresis: float = 1.1,
    ) -> None:
        self.alphas = [float(a) for a in alphas]
        self.dim = int(dim)
        self.dt = positive_scalar(dt, "dt")
        self.dwell_time = positive_scalar(dwell_time, "dwell_time", allow_zero=True)
        self.pe_forgetting = positive_scalar(pe_forgetting, "pe_forgetting", allow_zero=True)
        self.criterion = check_choice(criterion, CRITERIA, "criterion")
        self.hysteresis = positive_scalar(hysteresis, "hysteresis")
        if self.hysteresis < 1.0:
            raise ParameterError(
                f"hysteresis must be >= 1, got {hysteresis!r}",
                name="hysteresis",
                value=hysteresis,
                expected=">= 1",
            )
        self._stride = max(1, round(positive_scalar(sample_period, "sample_period") / dt))
        self._refresh = max(1, round(positive_scalar(refresh_period, "refresh_period") / dt))
        self._decay = float(np.exp(-self.pe_forgetting * self._stride * self.dt))
        self.reset()

    def reset(self) -> None:
        """Forget all excitation and go back to the first order."""
        n = len(self.alphas)
        self.Q = np.zeros((n, self.dim, self.dim))
        self.pe = np.zeros(n)
        self.residual = np.zeros(n)
        self.score = np.zeros(n)
        self.index = 0
        self._count = 0
        self._last_switch: float | None = None

    @property
    def alpha(self) -> float:
        """Order in use."""
        return self.alphas[self.index]

    def samples_next(self) -> bool:
        """Whether the next :meth:`update` accumulates its sample (else ``residual`` is unused)."""
        return self._count % self._stride == 0

    def skips_next(self) -> bool:
        """Whether the next :meth:`update` neither samples nor refreshes (it needs no ``W``)."""
        count = self._count
        return (
            self._last_switch is not None
            and count % self._stride != 0
            and count % self._refresh != 0
        )

    def skip(self) -> int:
        """:meth:`update` on a step where :meth:`skips_next` holds: count it, return the index."""
        self._count += 1
        return self.index

    def update(self, t: float, W: FloatArray, residual: FloatArray | None = None) -> int:
        r"""Account for this sample and return the order index to use.

        Args:
            t: Time [s].
            W: Filtered regressors of every order, shape (n_orders, nv, dim).
            residual: A-priori residuals :math:`W_j\hat\theta - y_j`, shape
                (n_orders, nv) [N m] (needed by ``criterion="noise"``; without
                them the raw excitation decides).
        """
        if self._last_switch is None:
            self._last_switch = float(t)
        count = self._count
        self._count += 1
        if count % self._stride == 0:
            weight = self._stride * self.dt
            self.Q *= self._decay
            self.Q += weight * np.matmul(W.transpose(0, 2, 1), W)
            self.residual *= self._decay
            if residual is not None:
                self.residual += weight * np.einsum("ji,ji->j", residual, residual)
        if count % self._refresh == 0 and count > 0:
            self.pe = np.asarray(np.linalg.eigvalsh(self.Q)[:, 0], dtype=float)
            self.score = self._score()
            if len(self.alphas) > 1 and float(t) - self._last_switch >= self.dwell_time:
                best = int(np.argmax(self.score))
                current = self.score[self.index]
                if best != self.index and self.score[best] > self.hysteresis * current:
                    self.index = best
                    self._last_switch = float(t)
        return self.index

    def _score(self) -> FloatArray:
        if self.criterion == "excitation" or not np.all(self.residual > 0.0):
            return self.pe.copy()
        return np.asarray(self.pe / self.residual, dtype=float)


__all__ = ["CRITERIA", "OrderSelector"]
