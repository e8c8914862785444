r"""The constant gain :math:`P = \Gamma` (the paper's law), and Slotine and Li's tracking step.

With the data frozen at the period's midpoint, the law
:math:`\dot\theta = -\Gamma\bar b - \Gamma\bar W^T(\bar W\theta - \bar y)` is linear with
constant coefficients and integrated exactly by the push-through identity (one
``nv x nv`` eigendecomposition); ``implicit_euler`` takes the end-point data and the
Woodbury identity. ``docs/theory.md`` ("The adaptation's integration") derives both.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import ArrayLike

from ...records import Record
from ...types import FloatArray
from .cholesky import average_with_previous, cholesky_solve, keep_sample, residual
from .law import GainLaw
from .record import (
    CONSTANT,
    DIAGONAL,
    DONE,
    DT,
    IMPLICIT_EULER,
    INTEGRATION,
    MIDPOINT,
    NOT_FINITE,
    STARTED,
    TRACKING,
    gain_arrays,
    weigh,
)

#: Below this ``dt * sigma`` the step function uses its Taylor series.
_SERIES_BELOW = 1e-2


@numba.njit(cache=True, nogil=True)
def _psi(x: float) -> float:
    """``(1 - e^-x - x) / x^2`` for ``x >= 0``, accurately."""
    if x < _SERIES_BELOW:
        return -0.5 + x * (1.0 / 6.0 - x * (1.0 / 24.0 - x / 120.0))
    return (-math.expm1(-x) - x) / (x * x)


@numba.njit(cache=True, nogil=True)
def _exact(
    record: Record, Wm: FloatArray, ym: FloatArray, bm: FloatArray, theta: FloatArray,
    theta_out: FloatArray,
) -> int:  # fmt: skip
    r"""The exact flow over ``dt`` of :math:`\dot\theta = -\Gamma b - \Gamma W^T(W\theta - y)`."""
    nv, dim = Wm.shape
    gamma, diagonal, dt = record.gamma, record.codes[DIAGONAL] != 0, record.scalars[DT]
    work = record.work
    G = work[:nv, :dim]  # G^T = W Gamma, (nv, dim)
    rate = work[nv, :dim]
    e = work[nv + 1, :nv]
    Wr = work[nv + 2, :nv]
    for j in range(nv):
        s = 0.0
        for a in range(dim):
            s += Wm[j, a] * theta[a]
        e[j] = s - ym[j]
        for a in range(dim):
            if diagonal:
                G[j, a] = gamma[0, a] * Wm[j, a]
            else:
                s = 0.0
                for c in range(dim):
                    s += Wm[j, c] * gamma[c, a]
                G[j, a] = s
    for a in range(dim):
        if diagonal:
            s = gamma[0, a] * bm[a]
        else:
            s = 0.0
            for c in range(dim):
                s += gamma[a, c] * bm[c]
        r = 0.0
        for j in range(nv):
            r += G[j, a] * e[j]
        rate[a] = -s - r
    S = np.empty((nv, nv))
    for i in range(nv):
        for j in range(i + 1):
            s = 0.0
            for a in range(dim):
                s += Wm[i, a] * G[j, a]
            S[i, j] = s
    for i in range(nv):  # symmetric by construction: the lower triangle mirrored
        for j in range(i):
            S[j, i] = S[i, j]
    if not np.all(np.isfinite(S)):
        return NOT_FINITE
    sigma, U = np.linalg.eigh(S)
    for i in range(nv):
        s = 0.0
        for a in range(dim):
            s += Wm[i, a] * rate[a]
        Wr[i] = s
    for k in range(nv):  # weights_k (U^T W rate)_k, the eigen-coordinates
        s = 0.0
        for i in range(nv):
            s += U[i, k] * Wr[i]
        x = dt * max(sigma[k], 0.0)
        work[nv + 3, k] = dt * _psi(x) * s
    for i in range(nv):
        s = 0.0
        for k in range(nv):
            s += U[i, k] * work[nv + 3, k]
        Wr[i] = s
    for a in range(dim):
        s = 0.0
        for j in range(nv):
            s += G[j, a] * Wr[j]
        theta_out[a] = theta[a] + dt * (rate[a] + s)
    return DONE


@numba.njit(cache=True, nogil=True)
def _woodbury(
    record: Record, W: FloatArray, y: FloatArray, Yts: FloatArray, theta: FloatArray,
    theta_out: FloatArray,
) -> int:  # fmt: skip
    r"""Implicit Euler: :math:`\theta_+ = \theta - dt\,(\Gamma^{-1} + dt W^TW)^{-1}g`, Woodbury.

    :math:`x = \Gamma g`, :math:`G = \Gamma W^T`, :math:`(W G + I/dt) z = W x`,
    :math:`g = Y^Ts + W^T(W\theta - y)`; a least-squares solve where the ``nv x nv``
    matrix is not numerically positive definite.
    """
    nv, dim = W.shape
    gamma, diagonal, dt = record.gamma, record.codes[DIAGONAL] != 0, record.scalars[DT]
    work = record.work
    g = work[0, :dim]
    x = work[1, :dim]
    rhs = work[2, :nv]
    G = work[3 : 3 + nv, :dim]
    S = work[3 + nv : 3 + 2 * nv, :nv]
    L = work[3 + 2 * nv : 3 + 3 * nv, :nv]
    e = work[3 + 3 * nv, :nv]
    residual(W, theta, y, e)
    for a in range(dim):
        g[a] = Yts[a]
    for j in range(nv):
        ej = e[j]
        for a in range(dim):
            g[a] += W[j, a] * ej
    if diagonal:
        for a in range(dim):
            x[a] = gamma[0, a] * g[a]
        for j in range(nv):
            for a in range(dim):
                G[j, a] = gamma[0, a] * W[j, a]
    else:
        for a in range(dim):
            s = 0.0
            for b in range(dim):
                s += gamma[a, b] * g[b]
            x[a] = s
        for j in range(nv):
            for a in range(dim):
                s = 0.0
                for b in range(dim):
                    s += W[j, b] * gamma[b, a]
                G[j, a] = s
    for i in range(nv):
        s = 0.0
        for a in range(dim):
            s += W[i, a] * x[a]
        rhs[i] = s
        for j in range(nv):
            s = 0.0
            for a in range(dim):
                s += W[i, a] * G[j, a]
            S[i, j] = s
        S[i, i] += 1.0 / dt
    if not (np.all(np.isfinite(S)) and np.all(np.isfinite(rhs))):
        return NOT_FINITE
    if not cholesky_solve(S, L, rhs):
        for i in range(nv):
            s = 0.0
            for a in range(dim):
                s += W[i, a] * x[a]
            rhs[i] = s
        rhs[:] = np.linalg.lstsq(S.copy(), rhs.copy())[0]
    for a in range(dim):
        s = x[a]
        for j in range(nv):
            s -= G[j, a] * rhs[j]
        theta_out[a] = theta[a] - dt * s
    return DONE


@numba.njit(cache=True, nogil=True)
def constant_step(
    record: Record, theta: FloatArray, Yts: FloatArray, W: FloatArray, y: FloatArray,
    theta_out: FloatArray,
) -> int:  # fmt: skip
    """One step of the constant-gain law (see :class:`ConstantGain`); writes ``theta_out``."""
    W, y = weigh(record, W, y)
    if record.codes[INTEGRATION] == IMPLICIT_EULER:
        return _woodbury(record, W, y, Yts, theta, theta_out)
    midpoint = record.midpoint
    if record.codes[STARTED] == 0:  # the first sample of a run: keep it
        keep_sample(midpoint, W, y, Yts)
        record.codes[STARTED] = 1
        theta_out[:] = theta
        return DONE
    W_mid, y_mid, Yts_mid = average_with_previous(midpoint, W, y, Yts)
    return _exact(record, W_mid, y_mid, Yts_mid, theta, theta_out)


@numba.njit(cache=True, nogil=True)
def tracking_step(
    record: Record, theta: FloatArray, Yts: FloatArray, W: FloatArray, y: FloatArray,
    theta_out: FloatArray,
) -> int:  # fmt: skip
    r"""Slotine and Li's explicit step :math:`\theta_+ = \theta - dt\,\Gamma Y^Ts` (no ``W``)."""
    gamma, diagonal, dt = record.gamma, record.codes[DIAGONAL] != 0, record.scalars[DT]
    dim = theta.size
    for a in range(dim):
        if diagonal:
            s = gamma[0, a] * Yts[a]
        else:
            s = 0.0
            for b in range(dim):
                s += gamma[a, b] * Yts[b]
        theta_out[a] = theta[a] - dt * s
    return DONE


class ConstantGain(GainLaw):
    r"""The constant gain :math:`P = \Gamma` of the paper.

    Args:
        Gamma: :math:`\Gamma`, SPD ``(dim, dim)`` (copied).
        dt: Control period [s].
        nv: Number of joints (rows of ``W``; 0: sized at the first step).
        R: Weight of the identification error, SPD ``(nv, nv)`` (``None``: identity).
        integration: ``"midpoint"`` (the exact flow for the period's midpoint data)
            or ``"implicit_euler"`` (end-point data, first order).
    """

    name = "constant"
    kernel = staticmethod(constant_step)

    def __init__(
        self,
        Gamma: ArrayLike,
        dt: float,
        nv: int = 0,
        *,
        R: FloatArray | None = None,
        integration: str = "midpoint",
    ) -> None:
        scheme = {"midpoint": MIDPOINT, "implicit_euler": IMPLICIT_EULER}[integration]
        super().__init__(gain_arrays(np.asarray(Gamma, dtype=float), nv, dt, CONSTANT, scheme, R))
        self.integration = integration


class TrackingGain(GainLaw):
    r"""Slotine and Li's tracking law :math:`\dot{\hat\theta} = -\Gamma Y^Ts`, explicit Euler.

    Args:
        Gamma: :math:`\Gamma`, SPD ``(dim, dim)`` (copied).
        dt: Control period [s].
    """

    name = "tracking"
    kernel = staticmethod(tracking_step)

    def __init__(self, Gamma: ArrayLike, dt: float) -> None:
        super().__init__(gain_arrays(np.asarray(Gamma, dtype=float), 0, dt, TRACKING, MIDPOINT))


__all__ = ["ConstantGain", "TrackingGain", "constant_step", "tracking_step"]
