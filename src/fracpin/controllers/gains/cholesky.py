"""Dense linear algebra of the gain laws' kernels: Cholesky solves, residuals, midpoint averages.

Small, allocation-free compiled helpers shared by the laws of
:mod:`fracpin.controllers.gains`: sums run in index order, so a law's step
gives the same bits on every machine (no BLAS reduction order).
"""

from __future__ import annotations

import numba
import numpy as np

from ...types import FloatArray


@numba.njit(cache=True, nogil=True)
def residual(W: FloatArray, theta: FloatArray, y: FloatArray, e: FloatArray) -> None:
    """``e = W theta - y``."""
    nv, dim = W.shape
    for j in range(nv):
        s = -y[j]
        for a in range(dim):
            s += W[j, a] * theta[a]
        e[j] = s


@numba.njit(cache=True, nogil=True)
def cholesky_solve(A: FloatArray, U: FloatArray, x: FloatArray) -> bool:
    r"""Solve ``A x = b`` in place (``x`` holds ``b``) with ``A = U^T U``; False if not SPD.

    Right-looking (outer-product) on the upper factor ``U`` (row-major), so the
    updates are contiguous rows the compiler vectorises; every entry is still
    :math:`U_{ba} = (A_{ab} - \sum_{k<b} U_{ka}U_{kb}) / U_{bb}` with the terms
    subtracted in ascending ``k``, as one dot product at a time would: the same
    bits on every machine, no reassociation. ``A``'s lower triangle is read.
    """
    n = A.shape[0]
    for i in range(n):
        for j in range(i, n):
            U[i, j] = A[j, i]
    for k in range(n):  # loops over slices from 0: the compiler proves the indices >= 0
        d = U[k, k]
        if not d > 0.0:
            return False
        d = np.sqrt(d)
        U[k, k] = d
        row = U[k, k + 1 :]
        m = n - k - 1
        for j in range(m):
            row[j] /= d
        for i in range(m):
            f = row[i]
            target = U[k + 1 + i, k + 1 + i :]
            source = row[i:]
            for j in range(m - i):
                target[j] -= f * source[j]
    for k in range(n):  # forward: U^T z = b, column by column
        xk = x[k] / U[k, k]
        x[k] = xk
        row = U[k, k + 1 :]
        rest = x[k + 1 :]
        for a in range(n - k - 1):
            rest[a] -= row[a] * xk
    for a in range(n - 1, -1, -1):  # back: U x = z
        s = x[a]
        row = U[a]
        for k in range(a + 1, n):
            s -= row[k] * x[k]
        x[a] = s / U[a, a]
    return True


@numba.njit(cache=True, nogil=True)
def inverse_trace(U: FloatArray, X: FloatArray) -> float:
    r""":math:`\operatorname{tr}(A^{-1}) = \|U^{-T}\|_F^2` for ``A = U^T U`` (``U`` upper).

    ``X`` (scratch, ``(n, n)``) becomes :math:`U^{-T}` (lower), row operations in
    ascending ``k`` as column-by-column substitution would do them.
    """
    n = U.shape[0]
    for a in range(n):
        for j in range(n):
            X[a, j] = 1.0 if a == j else 0.0
    for k in range(n):
        d = U[k, k]
        xk = X[k]
        for j in range(k + 1):
            xk[j] /= d
        row = U[k]
        for a in range(k + 1, n):
            f = row[a]
            target = X[a]
            for j in range(k + 1):
                target[j] -= f * xk[j]
    total = 0.0
    for j in range(n):
        for a in range(j, n):
            total += X[a, j] * X[a, j]
    return total


@numba.njit(cache=True, nogil=True)
def sample_views(slab: FloatArray, nv: int, dim: int) -> tuple[FloatArray, FloatArray, FloatArray]:
    """``(W, y, Y^Ts)`` as contiguous views of one ``midpoint`` slab (``(nv + 2, width)``)."""
    flat = slab.reshape(slab.size)
    end = nv * dim
    return flat[:end].reshape((nv, dim)), flat[end : end + nv], flat[end + nv : end + nv + dim]


@numba.njit(cache=True, nogil=True)
def average_with_previous(
    midpoint: FloatArray, W: FloatArray, y: FloatArray, Yts: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    r"""Average ``W``, ``y`` and :math:`Y^Ts` with the previous sample's; return the averages.

    ``midpoint`` is ``(2, nv + 2, max(nv, dim))``: ``[0]`` holds the previous
    sample (:func:`sample_views`) and is replaced by this one; the averages are
    contiguous views of ``[1]``.
    """
    nv, dim = W.shape
    W0, y0, Yts0 = sample_views(midpoint[0], nv, dim)
    W1, y1, Yts1 = sample_views(midpoint[1], nv, dim)
    for j in range(nv):
        for a in range(dim):
            w = W[j, a]
            W1[j, a] = 0.5 * (W0[j, a] + w)
            W0[j, a] = w
        value = y[j]
        y1[j] = 0.5 * (y0[j] + value)
        y0[j] = value
    for a in range(dim):
        value = Yts[a]
        Yts1[a] = 0.5 * (Yts0[a] + value)
        Yts0[a] = value
    return W1, y1, Yts1


@numba.njit(cache=True, nogil=True)
def keep_sample(midpoint: FloatArray, W: FloatArray, y: FloatArray, Yts: FloatArray) -> None:
    """Copy this sample's data into ``midpoint[0]`` (the first sample of a run)."""
    nv, dim = W.shape
    W0, y0, Yts0 = sample_views(midpoint[0], nv, dim)
    for j in range(nv):
        for a in range(dim):
            W0[j, a] = W[j, a]
        y0[j] = y[j]
    for a in range(dim):
        Yts0[a] = Yts[a]


__all__ = [
    "average_with_previous",
    "cholesky_solve",
    "inverse_trace",
    "keep_sample",
    "residual",
    "sample_views",
]
