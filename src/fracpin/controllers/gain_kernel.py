r"""Compiled (numba) implicit parameter steps of :class:`~fracpin.controllers.gain.AdaptationGain`.

The same arithmetic as the numpy path (identity weight ``R``, no forgetting),
in one call and without temporaries:

- :func:`least_squares_step`: :math:`P^{-1} \leftarrow P^{-1} + dt\,W^TW`, then
  :math:`\hat\theta \leftarrow \hat\theta - dt\,(P^{-1})^{-1}[Y^Ts + W^T(W\hat\theta - y)]`
  by a Cholesky factorisation; :func:`midpoint_least_squares_step` first
  averages the data with the previous sample's (the midpoint scheme);
- :func:`constant_step`: the same with :math:`P = \Gamma` fixed, by the Woodbury
  identity (an ``nv x nv`` factorisation).

Both also return the identification error :math:`W\hat\theta_{k+1} - y` that
the controller records. They return ``False`` when a matrix is not numerically
positive definite; the caller then takes the numpy path (least-squares solve).
"""

from __future__ import annotations

import numba
import numpy as np

from ..types import FloatArray


@numba.njit(cache=True, nogil=True)
def _residual(W: FloatArray, theta: FloatArray, y: FloatArray, e: FloatArray) -> None:
    """``e = W theta - y``."""
    nv, dim = W.shape
    for j in range(nv):
        s = -y[j]
        for a in range(dim):
            s += W[j, a] * theta[a]
        e[j] = s


@numba.njit(cache=True, nogil=True)
def _cholesky_solve(A: FloatArray, L: FloatArray, x: FloatArray) -> bool:
    r"""Solve ``A x = b`` in place (``x`` holds ``b``) with ``A = L L^T``; False if not SPD.

    Column by column (left-looking), four rows at a time: every entry is
    :math:`L_{ab} = (A_{ab} - \sum_{k<b} L_{ak}L_{bk}) / L_{bb}` summed in the
    same order as one row at a time (so the same bits), but four independent
    sums run together instead of one chain of dependent additions.
    """
    n = A.shape[0]
    for b in range(n):
        s = A[b, b]
        for k in range(b):
            s -= L[b, k] * L[b, k]
        if not s > 0.0:
            return False
        d = np.sqrt(s)
        L[b, b] = d
        a = b + 1
        while a + 3 < n:
            s0 = A[a, b]
            s1 = A[a + 1, b]
            s2 = A[a + 2, b]
            s3 = A[a + 3, b]
            for k in range(b):
                lb = L[b, k]
                s0 -= L[a, k] * lb
                s1 -= L[a + 1, k] * lb
                s2 -= L[a + 2, k] * lb
                s3 -= L[a + 3, k] * lb
            L[a, b] = s0 / d
            L[a + 1, b] = s1 / d
            L[a + 2, b] = s2 / d
            L[a + 3, b] = s3 / d
            a += 4
        while a < n:
            s0 = A[a, b]
            for k in range(b):
                s0 -= L[a, k] * L[b, k]
            L[a, b] = s0 / d
            a += 1
    for a in range(n):
        s = x[a]
        for k in range(a):
            s -= L[a, k] * x[k]
        x[a] = s / L[a, a]
    for a in range(n - 1, -1, -1):
        s = x[a]
        for k in range(a + 1, n):
            s -= L[k, a] * x[k]
        x[a] = s / L[a, a]
    return True


@numba.njit(cache=True, nogil=True)
def average_with_previous(
    midpoint: FloatArray, W: FloatArray, y: FloatArray, Yts: FloatArray
) -> None:
    r"""Average ``W``, ``y`` and :math:`Y^Ts` with the previous sample's, into ``midpoint[1]``.

    ``midpoint`` is ``(2, nv + 2, max(nv, dim))``: ``[0]`` holds the previous
    sample's ``W`` (rows ``:nv``), ``y`` (row ``nv``) and :math:`Y^Ts` (row
    ``nv + 1``) and is replaced by this sample's.
    """
    nv, dim = W.shape
    previous = midpoint[0]
    middle = midpoint[1]
    for j in range(nv):
        for a in range(dim):
            w = W[j, a]
            middle[j, a] = 0.5 * (previous[j, a] + w)
            previous[j, a] = w
        value = y[j]
        middle[nv, j] = 0.5 * (previous[nv, j] + value)
        previous[nv, j] = value
    for a in range(dim):
        value = Yts[a]
        middle[nv + 1, a] = 0.5 * (previous[nv + 1, a] + value)
        previous[nv + 1, a] = value


@numba.njit(cache=True, nogil=True)
def _least_squares(
    P_inv: FloatArray,
    P_next: FloatArray,
    W: FloatArray,
    y: FloatArray,
    theta: FloatArray,
    Yts: FloatArray,
    dt: float,
    work: FloatArray,
    theta_out: FloatArray,
    e_out: FloatArray,
) -> bool:
    """The body of :func:`least_squares_step` (same arguments)."""
    nv, dim = W.shape
    L = work[:dim]
    step = work[dim]
    _residual(W, theta, y, e_out)
    for a in range(dim):
        step[a] = Yts[a]
    for j in range(nv):
        ej = e_out[j]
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
    if not _cholesky_solve(P_next, L, step):
        return False
    for a in range(dim):
        theta_out[a] = theta[a] - dt * step[a]
    _residual(W, theta_out, y, e_out)
    return True


@numba.njit(
    "b1(f8[:, ::1], f8[:, ::1], f8[:, :], f8[:], f8[:], f8[:], f8, f8[:, ::1], f8[::1], f8[::1])",
    cache=True,
    nogil=True,
)
def least_squares_step(
    P_inv: FloatArray,
    P_next: FloatArray,
    W: FloatArray,
    y: FloatArray,
    theta: FloatArray,
    Yts: FloatArray,
    dt: float,
    work: FloatArray,
    theta_out: FloatArray,
    e_out: FloatArray,
) -> bool:
    r"""One implicit least-squares step.

    Args:
        P_inv: Information matrix :math:`P^{-1}` ``(dim, dim)`` (read only).
        P_next: Set to :math:`P^{-1} + dt W^TW` ``(dim, dim)``.
        W: Filtered regressor ``(nv, dim)``.
        y: Filtered torque ``(nv,)`` [N m].
        theta: Estimate ``(dim,)``.
        Yts: :math:`Y^Ts` ``(dim,)``.
        dt: Control period [s].
        work: Scratch ``(dim + 2, dim)``.
        theta_out: Set to the new estimate ``(dim,)``.
        e_out: Set to :math:`W\hat\theta_{k+1} - y` ``(nv,)`` [N m].

    Returns:
        False if ``P_next`` is not numerically positive definite (then
        ``theta_out`` is not set).
    """
    return _least_squares(P_inv, P_next, W, y, theta, Yts, dt, work, theta_out, e_out)


@numba.njit(
    "b1(f8[:, ::1], f8[:, ::1], f8[:, :], f8[:], f8[:], f8[:], f8, f8[:, ::1], f8[:, :, ::1],"
    " f8[::1], f8[::1])",
    cache=True,
    nogil=True,
)
def midpoint_least_squares_step(
    P_inv: FloatArray,
    P_next: FloatArray,
    W: FloatArray,
    y: FloatArray,
    theta: FloatArray,
    Yts: FloatArray,
    dt: float,
    work: FloatArray,
    midpoint: FloatArray,
    theta_out: FloatArray,
    e_out: FloatArray,
) -> bool:
    r"""The least-squares step with the period's midpoint data, averaged here.

    ``midpoint[0]`` holds the previous sample's ``W`` (rows ``:nv``), ``y``
    (row ``nv``) and :math:`Y^Ts` (row ``nv + 1``); they are replaced by this
    sample's, and their averages :math:`(x_{k-1} + x_k)/2` (the numpy path's
    arithmetic) are written to ``midpoint[1]``, on which
    :func:`least_squares_step` runs. ``midpoint`` is ``(2, nv + 2, max(nv, dim))``;
    the other arguments are those of :func:`least_squares_step`.

    Returns:
        False if the information matrix is not numerically positive definite
        (the averages are in ``midpoint[1]`` all the same).
    """
    nv, dim = W.shape
    average_with_previous(midpoint, W, y, Yts)
    middle = midpoint[1]
    return _least_squares(
        P_inv, P_next, middle[:nv, :dim], middle[nv, :nv], theta, middle[nv + 1, :dim], dt, work,
        theta_out, e_out,
    )  # fmt: skip


@numba.njit(
    "b1(f8[:, ::1], b1, f8[:, :], f8[:], f8[:], f8[:], f8, f8[:, ::1], f8[::1], f8[::1])",
    cache=True,
    nogil=True,
)
def constant_step(
    gamma: FloatArray,
    diagonal: bool,
    W: FloatArray,
    y: FloatArray,
    theta: FloatArray,
    Yts: FloatArray,
    dt: float,
    work: FloatArray,
    theta_out: FloatArray,
    e_out: FloatArray,
) -> bool:
    r"""One implicit step with the constant gain :math:`\Gamma` (Woodbury identity).

    :math:`\hat\theta_{k+1} = \hat\theta_k - dt\,(x - G z)` with :math:`x = \Gamma g`,
    :math:`G = \Gamma W^T`, :math:`(W G + I/dt) z = W x`, :math:`g = Y^Ts + W^T(W\hat\theta_k - y)`.

    Args:
        gamma: :math:`\Gamma` ``(dim, dim)``, or its diagonal as ``(1, dim)`` if ``diagonal``.
        diagonal: Whether ``gamma`` holds only the diagonal.
        W: Filtered regressor ``(nv, dim)``.
        y: Filtered torque ``(nv,)`` [N m].
        theta: Estimate ``(dim,)``.
        Yts: :math:`Y^Ts` ``(dim,)``.
        dt: Control period [s].
        work: Scratch ``(3 nv + 3, max(dim, nv))``.
        theta_out: Set to the new estimate ``(dim,)``.
        e_out: Set to :math:`W\hat\theta_{k+1} - y` ``(nv,)`` [N m].
    """
    nv, dim = W.shape
    g = work[0, :dim]
    x = work[1, :dim]
    rhs = work[2, :nv]
    G = work[3 : 3 + nv, :dim]  # G^T = W Gamma, (nv, dim)
    S = work[3 + nv : 3 + 2 * nv, :nv]
    L = work[3 + 2 * nv : 3 + 3 * nv, :nv]
    _residual(W, theta, y, e_out)
    for a in range(dim):
        g[a] = Yts[a]
    for j in range(nv):
        ej = e_out[j]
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
    if not _cholesky_solve(S, L, rhs):
        return False
    for a in range(dim):
        s = x[a]
        for j in range(nv):
            s -= G[j, a] * rhs[j]
        theta_out[a] = theta[a] - dt * s
    _residual(W, theta_out, y, e_out)
    return True


__all__ = ["constant_step", "least_squares_step", "midpoint_least_squares_step"]
