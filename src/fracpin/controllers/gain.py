r"""Adaptation gain of the composite law and its discrete-time integration.

The composite law is :math:`\dot{\hat\theta} = -P\,[Y^T s + W^T R (W\hat\theta - y)]`.
Its identification term is a stiff linear decay (its rate
:math:`P W^T R W` can be far beyond :math:`1/dt`), so it is never integrated
explicitly. Two schemes (``integration=``):

``"midpoint"`` (default, second order). Over the period :math:`[t_{k-1}, t_k]`
the data :math:`(W, y, Y^T s)` are frozen at their midpoint values
:math:`\bar W = (W_{k-1} + W_k)/2` (same for :math:`y`, :math:`Y^T s`) and the
law is integrated *exactly* over the period:

- constant gain: :math:`\dot\theta = -\Gamma\bar b - G(\bar W\theta - \bar y)`,
  :math:`G = \Gamma\bar W^T R`, is linear with constant coefficients, so
  :math:`\theta_k = \theta_{k-1} + dt\,\varphi_1(-dt\,G\bar W)\,f_0` with
  :math:`f_0` the rate at :math:`\theta_{k-1}` and
  :math:`\varphi_1(z) = (e^z - 1)/z`. The push-through identity
  :math:`\varphi_1(-dt\,G\bar W) = I + G\,\psi(S)\,\bar W` with the symmetric
  :math:`S = \bar W G` (``nv x nv``) and
  :math:`\psi(\sigma) = dt\,(\varphi_1(-dt\sigma) - 1)/(dt\sigma)` needs one
  ``nv x nv`` symmetric eigendecomposition a step;
- least squares (no forgetting): :math:`\frac{d}{dt}(P^{-1}\theta) = \bar W^T R\bar y - \bar b`
  and :math:`\frac{d}{dt}P^{-1} = \bar W^T R \bar W` are exact to integrate:
  :math:`P^{-1}_k = P^{-1}_{k-1} + dt\,\bar W^T R\bar W` and
  :math:`P^{-1}_k\theta_k = P^{-1}_{k-1}\theta_{k-1} + dt\,(\bar W^T R\bar y - \bar b)`.

Freezing at the midpoint makes the scheme second order in ``dt`` (the
trapezoid/midpoint rule), and each step *is* the flow of the continuous law
for the frozen data, so it inherits its stability for every gain and ``dt``:
since :math:`\bar W\theta^* = \bar y` (each order's filter is exact on both
sides, and the average of two exact pairs is exact), the identification flow
contracts :math:`\tilde\theta^T\Gamma^{-1}\tilde\theta` (constant gain) or
keeps :math:`P^{-1}\tilde\theta` (least squares), as in continuous time. On
the paper's case with the constant gain, at the README's ``dt = 2e-4`` s, the
estimates after 10 s are within 0.1 percentage point of the ``dt -> 0`` limit
(the previous implicit Euler step was 2.6 points off).

``"implicit_euler"`` (first order, the previous scheme): the end-point data
and

.. math::

    (P^{-1} + dt\,W^T R W)\,\hat\theta_{k+1} = P^{-1}\hat\theta_k - dt\,(Y^T s - W^T R y),

with the constant gain applied by the Woodbury identity
:math:`P^+ = \Gamma - G (R^{-1}/dt + W G)^{-1} G^T`.

Gains:

- ``"constant"``: :math:`P = \Gamma` (the paper's choice).
- ``"least_squares"``: Slotine and Li's composite least-squares gain
  :math:`\frac{d}{dt}P^{-1} = -\lambda(t) P^{-1} + W^T R W`, from
  :math:`P^{-1}(0) = \Gamma^{-1}`, with the bounded-gain forgetting factor
  :math:`\lambda(t) = \lambda_0 (1 - \operatorname{tr}P / k_0)^+` (off when
  :math:`\lambda_0 = 0`). Since :math:`\|P\|_2 \le \operatorname{tr}P \le k_0`,
  the gain stays bounded while old data are forgotten (the forgetting is
  applied after the step, first order).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from scipy.linalg import lapack

from ..types import FloatArray
from ..validation import as_gain, check_choice, positive_scalar
from .constant_kernel import midpoint_constant_step
from .gain_kernel import constant_step, least_squares_step, midpoint_least_squares_step
from .gain_numpy import MidpointBuffer, exact_constant_step, fallback_solve, woodbury_apply

GAIN_KINDS = ("constant", "least_squares")
INTEGRATIONS = ("midpoint", "implicit_euler")

_EMPTY = np.zeros(0)
_EMPTY.flags.writeable = False


class AdaptationGain:
    r"""The gain :math:`P` (kept as :math:`P^{-1}`) and the discrete update step.

    Args:
        Gamma: Initial (or constant) gain :math:`\Gamma`, SPD, size ``dim``.
        kind: ``"constant"`` or ``"least_squares"``.
        dt: Control period [s].
        R: Weight of the identification error, SPD ``nv x nv`` (``None``: identity).
        forgetting: Bounded-gain forgetting rate :math:`\lambda_0` [1/s] (least squares only).
        gain_bound: :math:`k_0`, bound on :math:`\operatorname{tr} P`
            (``None``: :math:`\operatorname{tr}\Gamma`).
        integration: ``"midpoint"`` (second order, exact for the frozen
            midpoint data) or ``"implicit_euler"`` (first order).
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
        integration: str = "midpoint",
    ) -> None:
        check_choice(kind, GAIN_KINDS, "gain")
        check_choice(integration, INTEGRATIONS, "integration")
        self.kind = kind
        self.integration = integration
        self.Gamma = np.array(Gamma, dtype=float)  # a copy: the caller may reuse its array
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
        self._R_factor: FloatArray | None = None
        if R is not None:
            self.R = np.array(R, dtype=float)
            self._S0 = np.asarray(np.linalg.inv(self.R), dtype=float) / self.dt
            # R = C C^T: C^T W and C^T y turn the weighted law into an unweighted one
            self._R_factor = np.asarray(np.linalg.cholesky(self.R).T, dtype=float)
        off_diagonal = self.Gamma - np.diag(np.diag(self.Gamma))
        self._Gamma_diag = None if np.any(off_diagonal) else np.diag(self.Gamma).copy()
        self._midpoint = MidpointBuffer(self.dim)  # the previous sample's data, and averages
        # The compiled least-squares step (gain_kernel) covers the identity weight
        # without forgetting, for both integrations; the constant gain's, the
        # implicit Euler step only (the midpoint one is an exponential).
        self._compiled = self.R is None and self.forgetting == 0.0
        self._gamma_kernel = np.ascontiguousarray(
            self.Gamma if self._Gamma_diag is None else self._Gamma_diag[None, :]
        )
        self._work = np.zeros((0, 0))
        self._spare = np.zeros((self.dim, self.dim))  # the next P^-1, swapped in
        self._estimates = np.zeros((2, self.dim))  # the estimates step returns, in turn
        self._turn = 0
        self._residual = np.zeros(0)  # the kernels' buffer for it
        self._no_residual = np.zeros(0)  # the constant gain's (its kernel writes none)
        self.residual = _EMPTY
        r"""After a compiled implicit Euler step, :math:`W\hat\theta_{k+1} - y` (else empty)."""

    def reset(self) -> None:
        r"""Return to :math:`P = \Gamma` and forget the previous sample."""
        self.P_inv = self.Gamma_inv.copy()
        self._midpoint.started = False
        self._spare = np.zeros((self.dim, self.dim))
        self.residual = _EMPTY

    def step(self, theta: FloatArray, Yts: FloatArray, W: FloatArray, y: FloatArray) -> FloatArray:
        r"""Return :math:`\hat\theta_{k}` from :math:`\hat\theta_{k-1}` and advance :math:`P^{-1}`.

        Args:
            theta: Current estimate, shape (dim,).
            Yts: :math:`Y^T s` at this sample, shape (dim,).
            W: Filtered regressor of the order in use at this sample, shape (nv, dim).
            y: Filtered torque of the order in use at this sample, shape (nv,) [N m].

        Returns:
            The new estimate. With the compiled step it is one of two buffers
            used in turn (overwritten two steps later): copy it to keep it.

        With ``"midpoint"`` the first call after :meth:`reset` only keeps the
        sample's data (copied) and returns ``theta``: the law is integrated from
        the first sample on. Every later call integrates over the period that
        ends at this sample.
        """
        compiled = self._compiled and W.dtype == y.dtype == theta.dtype == Yts.dtype == np.float64
        if self.integration == "implicit_euler":
            if compiled:
                theta_next = self._compiled_step(theta, Yts, W, y)
                if theta_next is not None:
                    return theta_next
            self.residual = _EMPTY
            return self._implicit_euler(theta, Yts, W, y)
        self.residual = _EMPTY
        if self._R_factor is not None:
            W = self._R_factor @ W
            y = self._R_factor @ y
        midpoint = self._midpoint
        if not midpoint.started:  # the first sample of a run: theta is the initial estimate
            midpoint.keep(W, y, Yts)
            return np.array(theta, dtype=float)
        if compiled and self.kind == "constant":
            return self._compiled_constant(theta, Yts, W, y)
        if compiled and self.kind == "least_squares":
            theta_next = self._compiled_midpoint(theta, Yts, W, y)
            if theta_next is not None:
                return theta_next
            return self.midpoint_fallback(theta, W.shape)  # not SPD: numpy, same averages
        W, y, Yts = midpoint.average(W, y, Yts)
        if self.kind == "constant":
            return self._exact_constant(theta, Yts, W, y)
        return self._least_squares_midpoint(theta, Yts, W, y)

    @property
    def fused(self) -> bool:
        """Whether the compiled midpoint steps apply (what a fused controller step needs).

        True for the midpoint integration with the identity weight, no
        forgetting, once a first sample is kept (:meth:`step` ran once).
        """
        return (
            self._compiled
            and self.integration == "midpoint"
            and self._R_factor is None
            and self._midpoint.started
        )

    def midpoint_buffers(self, nv: int) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Size the midpoint kernels' scratch for ``nv``; return ``(theta_next, work, residual)``.

        ``theta_next`` is the next of the two estimate buffers used in turn;
        ``residual`` is empty (but writable, as the kernels take it) for the
        constant gain, whose step writes none.
        """
        if self.kind == "least_squares":
            theta_next = self._prepare(nv)
            residual = self.residual
            self.residual = _EMPTY  # of the midpoint data, not of this sample's
            return theta_next, self._work, residual
        if self._work.shape != (nv + 4, max(nv, self.dim)):
            self._work = np.zeros((nv + 4, max(nv, self.dim)))
        self._turn ^= 1
        return self._estimates[self._turn], self._work, self._no_residual

    def accept_midpoint(self) -> None:
        """After a successful compiled least-squares step: the next ``P^-1`` becomes current."""
        self._spare, self.P_inv = self.P_inv, self._spare

    def midpoint_fallback(self, theta: FloatArray, shape: tuple[int, int]) -> FloatArray:
        """The numpy least-squares step on the averages the compiled step left (not SPD there)."""
        W, y, Yts = self._midpoint.views(1, shape)
        return self._least_squares_midpoint(theta, Yts, W, y)

    def _compiled_constant(
        self, theta: FloatArray, Yts: FloatArray, W: FloatArray, y: FloatArray
    ) -> FloatArray:
        """The exact constant-gain midpoint step in one compiled call (:mod:`.constant_kernel`)."""
        theta_next, work, _ = self.midpoint_buffers(W.shape[0])
        midpoint_constant_step(
            self._gamma_kernel, self._Gamma_diag is not None, W, y, theta, Yts, self.dt,
            self._midpoint.data, work, theta_next,
        )  # fmt: skip
        return theta_next

    def _compiled_midpoint(
        self, theta: FloatArray, Yts: FloatArray, W: FloatArray, y: FloatArray
    ) -> FloatArray | None:
        """The midpoint least-squares step in one compiled call (averages and the next ``P^-1``)."""
        theta_next, work, residual = self.midpoint_buffers(W.shape[0])
        done = midpoint_least_squares_step(
            self.P_inv, self._spare, W, y, theta, Yts, self.dt, work, self._midpoint.data,
            theta_next, residual,
        )  # fmt: skip
        if not done:
            return None
        self.accept_midpoint()
        return theta_next

    def _least_squares_midpoint(
        self, theta: FloatArray, Yts: FloatArray, W: FloatArray, y: FloatArray
    ) -> FloatArray:
        """The least-squares step on the midpoint data (numpy)."""
        dt = self.dt
        lhs = W.T @ W
        lhs *= dt
        lhs += self.P_inv
        grad = Yts + W.T @ (W @ theta - y)
        return self._least_squares_solve(theta, lhs, grad)

    def _exact_constant(
        self, theta: FloatArray, b: FloatArray, W: FloatArray, y: FloatArray
    ) -> FloatArray:
        r"""Exact step of :math:`\dot\theta = -\Gamma b - \Gamma W^T(W\theta - y)` (frozen data)."""
        return exact_constant_step(self.Gamma, self._Gamma_diag, self.dt, theta, b, W, y)

    def _least_squares_solve(
        self, theta: FloatArray, lhs: FloatArray, grad: FloatArray
    ) -> FloatArray:
        """Solve ``lhs step = grad``, keep ``lhs`` as the new information (with forgetting)."""
        dt = self.dt
        factor, step, info = lapack.dposv(lhs, grad, lower=0)
        if info != 0:  # numerically singular: fall back on a least-squares solve
            step = fallback_solve(lhs, grad)
        if self.forgetting > 0.0 and info == 0:
            inverse, _ = lapack.dtrtri(factor, lower=0)
            trace_P = float(np.sum(np.triu(inverse) ** 2))  # tr(P) with P = lhs^-1
            rate = self.forgetting * max(0.0, 1.0 - trace_P / self.gain_bound)
            lhs -= (dt * rate) * self.P_inv
        self.P_inv = lhs
        return np.asarray(theta - dt * step, dtype=float)

    def _implicit_euler(
        self, theta: FloatArray, Yts: FloatArray, W: FloatArray, y: FloatArray
    ) -> FloatArray:
        """The first-order implicit step with the end-point data."""
        dt = self.dt
        RW = W if self.R is None else self.R @ W
        grad = Yts + RW.T @ (W @ theta - y)
        if self.kind == "constant":
            return np.asarray(theta - dt * self._apply_constant(W, grad), dtype=float)
        lhs = W.T @ RW
        lhs *= dt
        lhs += self.P_inv
        return self._least_squares_solve(theta, lhs, grad)

    def _compiled_step(
        self, theta: FloatArray, Yts: FloatArray, W: FloatArray, y: FloatArray
    ) -> FloatArray | None:
        """The implicit step by :mod:`~fracpin.controllers.gain_kernel`; ``None`` if not SPD.

        The same arithmetic as :meth:`_implicit_euler` (and, with midpoint
        data, as the midpoint least-squares step). The estimate comes back in
        one of two buffers used in turn (the caller keeps the latest and passes
        it back), the new :math:`P^{-1}` in a spare buffer swapped with the old
        one: no allocation a step.
        """
        theta_next = self._prepare(W.shape[0])
        if self.kind == "least_squares":
            spare = self._spare
            done = least_squares_step(
                self.P_inv, spare, W, y, theta, Yts, self.dt, self._work, theta_next, self.residual
            )
            if done:
                self._spare, self.P_inv = self.P_inv, spare
        else:
            done = constant_step(
                self._gamma_kernel,
                self._Gamma_diag is not None,
                W, y, theta, Yts, self.dt, self._work, theta_next, self.residual,
            )  # fmt: skip
        return theta_next if done else None

    def _prepare(self, nv: int) -> FloatArray:
        """Size the kernels' scratch and residual for ``nv``; return the next estimate's buffer."""
        rows = self.dim + 2 if self.kind == "least_squares" else 3 * nv + 3
        if self._work.shape[0] != rows:
            self._work = np.zeros((rows, max(self.dim, nv)))
        if self._residual.shape != (nv,):
            self._residual = np.zeros(nv)
        self.residual = self._residual
        self._turn ^= 1
        return self._estimates[self._turn]

    def _apply_constant(self, W: FloatArray, g: FloatArray) -> FloatArray:
        """Return (Gamma^-1 + dt W'RW)^-1 g by the Woodbury identity."""
        S0 = None if self.R is None else self._S0
        return woodbury_apply(self.Gamma, self._Gamma_diag, S0, self.dt, W, g)


__all__ = ["GAIN_KINDS", "INTEGRATIONS", "AdaptationGain"]
