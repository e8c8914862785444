r"""The numpy steps of :class:`~fracpin.controllers.gain.AdaptationGain` with a constant gain.

What the compiled kernels (:mod:`~fracpin.controllers.gain_kernel`,
:mod:`~fracpin.controllers.constant_kernel`) do not cover, or cover only for
the identity weight: the exact (exponential) midpoint step of the constant
gain, the Woodbury form of its implicit Euler step with any weight ``R``, the
least-squares fallback for a numerically singular system, and the buffer of
the midpoint scheme's previous sample. See :mod:`fracpin.controllers.gain`
for the schemes.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import lapack

from ..types import FloatArray

#: Below this ``dt * sigma`` the step function uses its Taylor series.
_SERIES_BELOW = 1e-2


def psi(x: FloatArray) -> FloatArray:
    r"""Return :math:`(\varphi_1(-x) - 1)/x = (1 - e^{-x} - x)/x^2` for ``x >= 0``, accurately."""
    out = np.empty_like(x)
    small = x < _SERIES_BELOW
    xs = x[small]
    out[small] = -0.5 + xs * (1.0 / 6.0 - xs * (1.0 / 24.0 - xs / 120.0))
    xl = x[~small]
    out[~small] = (-np.expm1(-xl) - xl) / (xl * xl)
    return out


def exact_constant_step(
    Gamma: FloatArray,
    Gamma_diag: FloatArray | None,
    dt: float,
    theta: FloatArray,
    b: FloatArray,
    W: FloatArray,
    y: FloatArray,
) -> FloatArray:
    r"""Exact step of :math:`\dot\theta = -\Gamma b - \Gamma W^T(W\theta - y)` (frozen data).

    Args:
        Gamma: The gain :math:`\Gamma` ``(dim, dim)``.
        Gamma_diag: Its diagonal when it is diagonal, else ``None``.
        dt: Control period [s].
        theta: Estimate ``(dim,)``.
        b: :math:`Y^Ts` ``(dim,)``.
        W: Filtered regressor ``(nv, dim)``.
        y: Filtered torque ``(nv,)`` [N m].

    Returns:
        The estimate after ``dt`` (push-through identity: one ``nv x nv`` eigendecomposition).
    """
    if Gamma_diag is not None:
        G = Gamma_diag[:, None] * W.T
        rate = -(Gamma_diag * b) - G @ (W @ theta - y)
    else:
        G = Gamma @ W.T
        rate = -(Gamma @ b) - G @ (W @ theta - y)
    S = W @ G
    S += S.T
    S *= 0.5
    sigma, U = np.linalg.eigh(S)
    np.maximum(sigma, 0.0, out=sigma)
    weights = dt * psi(dt * sigma)
    correction = G @ (U @ (weights * (U.T @ (W @ rate))))
    return np.asarray(theta + dt * (rate + correction), dtype=float)


def woodbury_apply(
    Gamma: FloatArray,
    Gamma_diag: FloatArray | None,
    S0: FloatArray | None,
    dt: float,
    W: FloatArray,
    g: FloatArray,
) -> FloatArray:
    r"""Return :math:`(\Gamma^{-1} + dt\,W^TRW)^{-1} g` by the Woodbury identity.

    Args:
        Gamma: The gain :math:`\Gamma` ``(dim, dim)``.
        Gamma_diag: Its diagonal when it is diagonal, else ``None``.
        S0: :math:`R^{-1}/dt` ``(nv, nv)``, or ``None`` for the identity weight.
        dt: Control period [s].
        W: Filtered regressor ``(nv, dim)``.
        g: Right-hand side ``(dim,)``.
    """
    if Gamma_diag is not None:
        G = Gamma_diag[:, None] * W.T
        x = Gamma_diag * g
    else:
        G = Gamma @ W.T
        x = Gamma @ g
    S = W @ G
    if S0 is None:
        S.reshape(-1)[:: S.shape[0] + 1] += 1.0 / dt  # diagonal (S is contiguous)
    else:
        S += S0
    _, z, info = lapack.dposv(S, W @ x, lower=0)
    if info != 0:
        z = fallback_solve(S, W @ x)
    return np.asarray(x - G @ z, dtype=float)


class MidpointBuffer:
    """The previous sample's ``(W, y, Y^T s)`` and the period's averages, preallocated.

    ``data`` is ``(2, nv + 2, max(nv, dim))``: ``data[0]`` the previous sample
    (``W`` in rows ``:nv``, ``y`` in row ``nv``, :math:`Y^Ts` in row ``nv + 1``),
    ``data[1]`` the averages, as the compiled midpoint steps read and write them.

    Args:
        dim: Number of parameters.
    """

    def __init__(self, dim: int) -> None:
        self.dim = int(dim)
        self.data = np.zeros((2, 0, 0))
        self.started = False
        """Whether a first sample has been kept since the last reset."""

    def views(self, row: int, shape: tuple[int, ...]) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(W, y, Yts)`` in ``data[row]`` (0: the previous sample's, 1: the averages)."""
        nv, dim = shape
        data = self.data[row]
        return data[:nv, :dim], data[nv, :nv], data[nv + 1, :dim]

    def keep(self, W: FloatArray, y: FloatArray, Yts: FloatArray) -> None:
        """Copy this sample's data (the next period's start) into ``data[0]``."""
        nv = W.shape[0]
        shape = (2, nv + 2, max(nv, self.dim))
        if self.data.shape != shape:
            self.data = np.zeros(shape)
        previous = self.views(0, W.shape)
        previous[0][...] = W
        previous[1][...] = y
        previous[2][...] = Yts
        self.started = True

    def average(
        self, W: FloatArray, y: FloatArray, Yts: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Return the averages with the previous sample (new arrays), then keep this one."""
        previous = self.views(0, W.shape)
        means = (0.5 * (previous[0] + W), 0.5 * (previous[1] + y), 0.5 * (previous[2] + Yts))
        self.keep(W, y, Yts)
        return means


def fallback_solve(matrix: FloatArray, rhs: FloatArray) -> FloatArray:
    """Least-squares solve; NaN (not LinAlgError) when the loop already diverged (non-finite data).

    The controller then reports the divergence with its dt hint
    (:class:`~fracpin.errors.SimulationDiverged`).
    """
    if not (np.all(np.isfinite(matrix)) and np.all(np.isfinite(rhs))):
        return np.full(np.shape(rhs), np.nan)
    return np.asarray(np.linalg.lstsq(matrix, rhs, rcond=None)[0], dtype=float)


__all__ = ["MidpointBuffer", "exact_constant_step", "fallback_solve", "psi", "woodbury_apply"]
