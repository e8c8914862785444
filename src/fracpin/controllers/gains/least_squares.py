r"""Slotine and Li's composite least-squares gain, with bounded-gain forgetting.

:math:`\tfrac{d}{dt}P^{-1} = -\lambda(t)P^{-1} + W^TRW` from :math:`P^{-1}(0) =
\Gamma^{-1}`, :math:`\lambda(t) = \lambda_0(1 - \operatorname{tr}P/k_0)^+`, integrated
exactly for the period's midpoint data (or by implicit Euler); the derivation is in
``docs/theory.md`` ("The adaptation's integration").
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import ArrayLike

from ...records import Record
from ...types import FloatArray
from ...validation import positive_scalar
from .cholesky import average_with_previous, cholesky_solve, inverse_trace, keep_sample
from .law import GainLaw
from .record import (
    BOUND,
    DONE,
    DT,
    FORGETTING,
    IMPLICIT_EULER,
    INTEGRATION,
    LEAST_SQUARES,
    MIDPOINT,
    NOT_FINITE,
    STARTED,
    gain_arrays,
    weigh,
)


@numba.njit(cache=True, nogil=True)
def _solve(
    record: Record, W: FloatArray, y: FloatArray, Yts: FloatArray, theta: FloatArray,
    theta_out: FloatArray,
) -> int:  # fmt: skip
    r"""``(P^{-1} + dt W^TW) step = Y^Ts + W^T(W\theta - y)``; the new :math:`P^{-1}` kept.

    With forgetting, :math:`P^{-1} \leftarrow P^{-1}_+ - dt\,\lambda P^{-1}` after the
    step, :math:`\lambda` from :math:`\operatorname{tr}P_+` (first order). Where the
    matrix is not numerically positive definite, a least-squares solve.
    """
    nv, dim = W.shape
    dt = record.scalars[DT]
    P_inv, P_next = record.P_inv, record.P_next
    work = record.work.reshape(record.work.size)  # contiguous scratch: vectorised loops
    square = dim * dim
    L = work[:square].reshape((dim, dim))  # W^T W's lower triangle, then the factor's upper one
    X = work[square : 2 * square].reshape((dim, dim))
    step = work[2 * square : 2 * square + dim]
    e = work[2 * square + dim : 2 * square + dim + nv]
    for j in range(nv):
        s = -y[j]
        for a in range(dim):
            s += W[j, a] * theta[a]
        e[j] = s
    for a in range(dim):
        step[a] = Yts[a]
    for j in range(nv):
        ej = e[j]
        for a in range(dim):
            step[a] += W[j, a] * ej
    for a in range(dim):  # lower triangle of W^T W
        for b in range(a + 1):
            L[a, b] = 0.0
    for j in range(nv):
        for a in range(dim):
            wa = W[j, a]
            for b in range(a + 1):
                L[a, b] += wa * W[j, b]
    for a in range(dim):
        for b in range(a + 1):
            value = L[a, b] * dt + P_inv[a, b]
            P_next[a, b] = value
            P_next[b, a] = value
    finite = True
    for a in range(dim):
        if not np.isfinite(step[a]):
            finite = False
    if not finite:
        return NOT_FINITE
    if cholesky_solve(P_next, L, step):
        rate = record.scalars[FORGETTING]
        if rate > 0.0:
            trace = inverse_trace(L, X)
            rate *= max(0.0, 1.0 - trace / record.scalars[BOUND])
            for a in range(dim):
                for b in range(dim):
                    P_next[a, b] -= (dt * rate) * P_inv[a, b]
    else:  # numerically singular: least squares on the same matrix (no forgetting)
        for a in range(dim):
            step[a] = Yts[a]
        for j in range(nv):
            for a in range(dim):
                step[a] += W[j, a] * e[j]
        for a in range(dim):
            for b in range(dim):
                L[a, b] = P_next[a, b]
        step[:] = np.linalg.lstsq(L.copy(), step.copy())[0]
    for a in range(dim):
        theta_out[a] = theta[a] - dt * step[a]
        for b in range(dim):
            P_inv[a, b] = P_next[a, b]
    return DONE


@numba.njit(cache=True, nogil=True)
def least_squares_step(
    record: Record, theta: FloatArray, Yts: FloatArray, W: FloatArray, y: FloatArray,
    theta_out: FloatArray,
) -> int:  # fmt: skip
    """One step of the least-squares law (see :class:`LeastSquaresGain`); writes ``theta_out``.

    Returns:
        ``DONE``, or ``NOT_FINITE`` when the data are not finite (``theta_out`` unset).
    """
    W, y = weigh(record, W, y)
    if record.codes[INTEGRATION] == MIDPOINT:
        midpoint = record.midpoint
        if record.codes[STARTED] == 0:  # the first sample of a run: keep it
            keep_sample(midpoint, W, y, Yts)
            record.codes[STARTED] = 1
            theta_out[:] = theta
            return DONE
        W_mid, y_mid, Yts_mid = average_with_previous(midpoint, W, y, Yts)
        return _solve(record, W_mid, y_mid, Yts_mid, theta, theta_out)
    return _solve(record, W, y, Yts, theta, theta_out)


class LeastSquaresGain(GainLaw):
    r"""The composite least-squares gain :math:`P` (kept as :math:`P^{-1}`), from :math:`\Gamma`.

    Args:
        Gamma: :math:`P(0)`, SPD ``(dim, dim)`` (copied).
        dt: Control period [s].
        nv: Number of joints (rows of ``W``; 0: sized at the first step).
        R: Weight of the identification error, SPD ``(nv, nv)`` (``None``: identity).
        forgetting: Bounded-gain forgetting rate :math:`\lambda_0` [1/s] (0: off).
        gain_bound: :math:`k_0`, the bound on :math:`\operatorname{tr}P` (``None``:
            :math:`\operatorname{tr}\Gamma`).
        integration: ``"midpoint"`` (second order, exact for the frozen midpoint
            data) or ``"implicit_euler"`` (first order).
    """

    name = "least_squares"
    kernel = staticmethod(least_squares_step)

    def __init__(
        self,
        Gamma: ArrayLike,
        dt: float,
        nv: int = 0,
        *,
        R: FloatArray | None = None,
        forgetting: float = 0.0,
        gain_bound: float | None = None,
        integration: str = "midpoint",
    ) -> None:
        scheme = {"midpoint": MIDPOINT, "implicit_euler": IMPLICIT_EULER}[integration]
        arrays = gain_arrays(np.asarray(Gamma, dtype=float), nv, dt, LEAST_SQUARES, scheme, R)
        arrays["scalars"][FORGETTING] = positive_scalar(forgetting, "forgetting", allow_zero=True)
        if gain_bound is not None:
            arrays["scalars"][BOUND] = positive_scalar(gain_bound, "gain_bound")
        super().__init__(arrays)
        self.integration = integration

    @property
    def forgetting(self) -> float:
        r"""The forgetting rate :math:`\lambda_0` [1/s]."""
        return float(self._arrays["scalars"][FORGETTING])

    @property
    def gain_bound(self) -> float:
        r""":math:`k_0`, the bound on :math:`\operatorname{tr}P`."""
        return float(self._arrays["scalars"][BOUND])


__all__ = ["LeastSquaresGain", "least_squares_step"]
