r"""Adaptation gain of the composite law and its implicit parameter update.

The composite law is :math:`\dot{\hat\theta} = -P\,[Y^T s + W^T R (W\hat\theta - y)]`.
Its identification term is a stiff linear decay (its rate
:math:`P W^T R W` can be far beyond :math:`1/dt`), so one step integrates it
implicitly and the tracking term explicitly:

.. math::

    (P^{-1} + dt\,W^T R W)\,\hat\theta_{k+1} = P^{-1}\hat\theta_k - dt\,(Y^T s - W^T R y),

which is :math:`(I + dt\,P W^T R W)\hat\theta_{k+1} = \hat\theta_k - dt\,P(Y^T s - W^T R y)`
multiplied by :math:`P^{-1}`, or equivalently

.. math::

    \hat\theta_{k+1} = \hat\theta_k - dt\,P^+\,[Y^T s + W^T R (W\hat\theta_k - y)],
    \qquad P^+ = (P^{-1} + dt\,W^T R W)^{-1},

stable for every gain and ``dt``. With the constant gain :math:`P^+` is applied
by the Woodbury identity, :math:`P^+ = \Gamma - G (R^{-1}/dt + W G)^{-1} G^T`
with :math:`G = \Gamma W^T`: an ``nv x nv`` solve instead of a ``dim x dim``
one. With the least-squares gain the information matrix :math:`P^{-1}` is
kept (it only grows, so it stays positive definite) and one SPD solve of size
``dim`` gives the step.

- ``"constant"``: :math:`P = \Gamma` (the paper's choice).
- ``"least_squares"``: Slotine and Li's composite least-squares gain
  :math:`\frac{d}{dt}P^{-1} = -\lambda(t) P^{-1} + W^T R W`, from
  :math:`P^{-1}(0) = \Gamma^{-1}`, with the bounded-gain forgetting factor
  :math:`\lambda(t) = \lambda_0 (1 - \operatorname{tr}P / k_0)^+` (off when
  :math:`\lambda_0 = 0`). Since :math:`\|P\|_2 \le \operatorname{tr}P \le k_0`,
  the gain stays bounded while old data are forgotten.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy.linalg import lapack

from ..types import FloatArray
from ..validation import as_gain, check_choice, positive_scalar

GAIN_KINDS = ("constant", "least_squares")


class AdaptationGain:
    r"""The gain :math:`P` (kept as :math:`P^{-1}`) and the implicit update step.

    Args:
        Gamma: Initial (or constant) gain :math:`\Gamma`, SPD, size ``dim``.
        kind: ``"constant"`` or ``"least_squares"``.
        dt: Control period [s].
        R: Weight of the identification error, SPD ``nv x nv`` (``None``: identity).
        forgetting: Bounded-gain forgetting rate :math:`\lambda_0` [1/s] (least squares only).
        gain_bound: :math:`k_0`, bound on :math:`\operatorname{tr} P`
            (``None``: :math:`\operatorname{tr}\Gamma`).
    """

    def __init__(
        self,
        Gamma: ArrayLike,
        kind: str,
        dt: float,
        *,
        R: FloatArray | None = None,
        forgetting: float = 0.0,
        gain_bound: float | None = None,
    ) -> None:
        check_choice(kind, GAIN_KINDS, "gain")
        self.kind = kind
        self.Gamma = np.asarray(Gamma, dtype=float)
        self.dim = self.Gamma.shape[0]
        as_gain(self.Gamma, self.dim, "Gamma")
        self.dt = positive_scalar(dt, "dt")
        self.forgetting = positive_scalar(forgetting, "forgetting", allow_zero=True)
        self.gain_bound = (
            float(np.trace(self.Gamma))
            if gain_bound is None
            else positive_scalar(gain_bound, "gain_bound")
        )
        self.Gamma_inv = np.linalg.inv(self.Gamma)
        self.Gamma_inv = 0.5 * (self.Gamma_inv + self.Gamma_inv.T)
        self.P_inv = self.Gamma_inv.copy()
        self.R: FloatArray | None = None
        self._S0: FloatArray = np.zeros((0, 0))
        if R is not None:
            self.R = np.asarray(R, dtype=float)
            self._S0 = np.asarray(np.linalg.inv(self.R), dtype=float) / self.dt
        off_diagonal = self.Gamma - np.diag(np.diag(self.Gamma))
        self._Gamma_diag = None if np.any(off_diagonal) else np.diag(self.Gamma).copy()

    def reset(self) -> None:
        r"""Return to :math:`P = \Gamma`."""
        self.P_inv = self.Gamma_inv.copy()

    def step(self, theta: FloatArray, Yts: FloatArray, W: FloatArray, y: FloatArray) -> FloatArray:
        r"""Return :math:`\hat\theta_{k+1}` and advance :math:`P^{-1}` (least squares).

        Args:
            theta: Current estimate, shape (dim,).
            Yts: :math:`Y^T s`, shape (dim,).
            W: Filtered regressor of the order in use, shape (nv, dim).
            y: Filtered torque of the order in use, shape (nv,) [N m].
        """
        dt = self.dt
        RW = W if self.R is None else self.R @ W
        grad = Yts + RW.T @ (W @ theta - y)
        if self.kind == "constant":
            return theta - dt * self._apply_constant(W, grad)
        lhs = W.T @ RW
        lhs *= dt
        lhs += self.P_inv
        factor, step, info = lapack.dposv(lhs, grad, lower=0)
        if info != 0:  # numerically singular: fall back on a least-squares solve
            step = np.linalg.lstsq(lhs, grad, rcond=None)[0]
        if self.forgetting > 0.0 and info == 0:
            inverse, _ = lapack.dtrtri(factor, lower=0)
            trace_P = float(np.sum(np.triu(inverse) ** 2))  # tr(P) with P = lhs^-1
            rate = self.forgetting * max(0.0, 1.0 - trace_P / self.gain_bound)
            lhs -= (dt * rate) * self.P_inv
        self.P_inv = lhs
        return np.asarray(theta - dt * step, dtype=float)

    def _apply_constant(self, W: FloatArray, g: FloatArray) -> FloatArray:
        """Return (Gamma^-1 + dt W'RW)^-1 g by the Woodbury identity."""
        if self._Gamma_diag is not None:
            G = self._Gamma_diag[:, None] * W.T
            x = self._Gamma_diag * g
        else:
            G = self.Gamma @ W.T
            x = self.Gamma @ g
        S = W @ G
        if self.R is None:
            S.reshape(-1)[:: S.shape[0] + 1] += 1.0 / self.dt  # diagonal (S is contiguous)
        else:
            S += self._S0
        _, z, info = lapack.dposv(S, W @ x, lower=0)
        if info != 0:
            z = np.linalg.lstsq(S, W @ x, rcond=None)[0]
        return np.asarray(x - G @ z, dtype=float)


__all__ = ["GAIN_KINDS", "AdaptationGain"]
