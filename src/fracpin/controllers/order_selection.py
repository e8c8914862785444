r"""Online choice of the fractional order from a persistent-excitation measure.

For each order :math:`\alpha_j` of the bank the selector keeps the
exponentially forgotten information matrix

.. math::

    Q_j(t) = \int_0^t e^{-\mu (t-\tau)}\, W_j^T(\tau) W_j(\tau)\, d\tau,

and its PE measure :math:`\rho_j = \lambda_{\min}(Q_j)`: the excitation, in
the weakest parameter direction, that order :math:`j` has seen over the last
:math:`\sim 1/\mu` seconds. The order in use is the one with the largest
:math:`\rho_j`, changed at most once per dwell time (no chattering).

Cost. :math:`Q_j` is accumulated from samples of :math:`W_j` taken every
``sample_period`` (2 ms by default: W is low-pass filtered and varies on the
time scale of the trajectory and of :math:`1/\lambda_f` — 8 ms at
:math:`\lambda_f = 120` — while :math:`Q_j` averages over :math:`1/\mu`, about
a second), and :math:`\rho_j` is refreshed every ``refresh_period``; between
refreshes the last values are reported. The measure is a heuristic for the
choice only; the adaptation itself uses every sample.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..types import FloatArray
from ..validation import positive_scalar


class OrderSelector:
    r"""PE-based choice among the orders of a filter bank, with a dwell time.

    Args:
        alphas: The orders of the bank.
        dim: Number of parameters (columns of W).
        dt: Control period [s].
        dwell_time: Shortest time between two changes of order [s].
        pe_forgetting: Forgetting rate :math:`\mu` of the information matrices [1/s].
        sample_period: Period at which :math:`W^T W` is accumulated [s].
        refresh_period: Period at which the PE measures are recomputed [s].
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
    ) -> None:
        self.alphas = [float(a) for a in alphas]
        self.dim = int(dim)
        self.dt = positive_scalar(dt, "dt")
        self.dwell_time = positive_scalar(dwell_time, "dwell_time", allow_zero=True)
        self.pe_forgetting = positive_scalar(pe_forgetting, "pe_forgetting", allow_zero=True)
        self._stride = max(1, round(positive_scalar(sample_period, "sample_period") / dt))
        self._refresh = max(1, round(positive_scalar(refresh_period, "refresh_period") / dt))
        self._decay = float(np.exp(-self.pe_forgetting * self._stride * self.dt))
        self.reset()

    def reset(self) -> None:
        """Forget all excitation and go back to the first order."""
        self.Q = np.zeros((len(self.alphas), self.dim, self.dim))
        self.pe = np.zeros(len(self.alphas))
        self.index = 0
        self._count = 0
        self._last_switch: float | None = None

    @property
    def alpha(self) -> float:
        """Order in use."""
        return self.alphas[self.index]

    def update(self, t: float, W: FloatArray) -> int:
        """Account for this sample's ``W`` (n_orders, nv, dim) and return the order index to use."""
        if self._last_switch is None:
            self._last_switch = float(t)
        count = self._count
        self._count += 1
        if count % self._stride == 0:
            self.Q *= self._decay
            self.Q += (self._stride * self.dt) * np.matmul(W.transpose(0, 2, 1), W)
        if count % self._refresh == 0 and count > 0:
            self.pe = np.asarray(np.linalg.eigvalsh(self.Q)[:, 0], dtype=float)
            if len(self.alphas) > 1 and float(t) - self._last_switch >= self.dwell_time:
                best = int(np.argmax(self.pe))
                if best != self.index and self.pe[best] > self.pe[self.index]:
                    self.index = best
                    self._last_switch = float(t)
        return self.index


__all__ = ["OrderSelector"]
