r"""Compiled (numba) midpoint step of the constant gain of :mod:`~fracpin.controllers.gain`.

The exact flow over one period of
:math:`\dot\theta = -\Gamma\bar b - \Gamma\bar W^T(\bar W\theta - \bar y)` with the
data frozen at the period's midpoint, by the push-through identity of
:func:`~fracpin.controllers.gain_numpy.exact_constant_step` (one ``nv x nv``
symmetric eigendecomposition), in one call: the averaging with the previous
sample, the products and the step function, without numpy temporaries. Sums
run in index order and the eigendecomposition is numba's LAPACK call, so the
result is the numpy step's to rounding (~1e-15 relative), not bit for bit.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ..types import FloatArray
from .gain_kernel import average_with_previous

#: Below this ``dt * sigma`` the step function uses its Taylor series (as the numpy step).
_SERIES_BELOW = 1e-2


@numba.njit(cache=True, nogil=True)
def _psi(x: float) -> float:
    """``(1 - e^-x - x) / x^2`` for ``x >= 0`` (:func:`~fracpin.controllers.gain_numpy.psi`)."""
    if x < _SERIES_BELOW:
        return -0.5 + x * (1.0 / 6.0 - x * (1.0 / 24.0 - x / 120.0))
    return (-math.expm1(-x) - x) / (x * x)


@numba.njit(
    "void(f8[:, ::1], b1, f8[:, :], f8[:], f8[:], f8[:], f8, f8[:, :, ::1], f8[:, ::1], f8[::1])",
    cache=True,
    nogil=True,
)
def midpoint_constant_step(
    gamma: FloatArray,
    diagonal: bool,
    W: FloatArray,
    y: FloatArray,
    theta: FloatArray,
    Yts: FloatArray,
    dt: float,
    midpoint: FloatArray,
    work: FloatArray,
    theta_out: FloatArray,
) -> None:
    r"""The exact constant-gain step on the midpoint data, averaged here.

    Args:
        gamma: :math:`\Gamma` ``(dim, dim)``, or its diagonal as ``(1, dim)`` if ``diagonal``.
        diagonal: Whether ``gamma`` holds only the diagonal.
        W: Filtered regressor at this sample ``(nv, dim)``.
        y: Filtered torque at this sample ``(nv,)`` [N m].
        theta: Estimate ``(dim,)``.
        Yts: :math:`Y^Ts` at this sample ``(dim,)``.
        dt: Control period [s].
        midpoint: ``(2, nv + 2, max(nv, dim))``: the previous sample's ``W``, ``y``,
            :math:`Y^Ts` in ``[0]`` (replaced by this sample's), their averages
            written to ``[1]`` (:class:`~fracpin.controllers.gain_numpy.MidpointBuffer`).
        work: Scratch ``(nv + 4, max(nv, dim))``.
        theta_out: Set to the new estimate ``(dim,)``.
    """
    nv, dim = W.shape
    average_with_previous(midpoint, W, y, Yts)
    middle = midpoint[1]
    Wm = middle[:nv, :dim]
    G = work[:nv, :dim]  # G^T = W Gamma, (nv, dim)
    rate = work[nv, :dim]
    e = work[nv + 1, :nv]
    Wr = work[nv + 2, :nv]
    for j in range(nv):
        s = 0.0
        for a in range(dim):
            s += Wm[j, a] * theta[a]
        e[j] = s - middle[nv, j]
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
            s = gamma[0, a] * middle[nv + 1, a]
        else:
            s = 0.0
            for c in range(dim):
                s += gamma[a, c] * middle[nv + 1, c]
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
    if not np.all(np.isfinite(S)):  # the loop diverged: NaN, reported by the controller
        for a in range(dim):
            theta_out[a] = np.nan
        return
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


__all__ = ["midpoint_constant_step"]
