r"""Quadrature of the Stieltjes representation of :math:`\mu/(s^\alpha + \mu)`.

:math:`H(s) = \int_0^\infty K(r)/(s + r)\,dr` is discretised in
:math:`x = \log r` by Gauss-Legendre panels (8 nodes) graded around the
density's peak :math:`r^* = \mu^{1/\alpha}`: the narrowest panel there is
:math:`\min(1, \sin(\alpha\pi)/(2\alpha))` wide (the peak sharpens as
:math:`\alpha \to 1`: a plain rule errs by ~1 at alpha = 0.95) and widths grow
linearly with the distance to it, up to 1. Each node is a mode
:math:`c_i/(s + r_i)`, :math:`c_i = w_i r_i K(r_i) > 0`.

- Rates below ``r_min`` are dropped: their step response over ``N`` samples
  is at most :math:`N \int_0^{r_{min}} K(r)\,dr`, kept below ``tol/100``.
- Rates above ``FAST_RATE`` (:math:`e^{-r} < 10^{-17}`: the mode settles
  within one sample) act as a direct term, whose DC gain is known in closed
  form (:func:`~fracpin.fractional.reference.dc_tail`).
"""

from __future__ import annotations

import numpy as np

from ..types import FloatArray
from .reference import dc_tail, stieltjes_density

FAST_RATE = 40.0
"""Rates [1/sample] above which a mode is folded into the direct term."""

_GAUSS_NODES = 8
_PANEL_MAX = 1.0  # widest quadrature panel in log r
_PANEL_GROWTH = 0.35  # panel width grows by this much per unit of log distance to r*


def _breakpoints(lo: float, hi: float, center: float, width0: float) -> FloatArray:
    """Panel edges on [lo, hi] in log r, narrowest (``width0``) at ``center``, growing away."""
    center = min(max(center, lo), hi)
    edges = [center]
    for direction, limit in ((1.0, hi), (-1.0, lo)):
        x = center
        while direction * (limit - x) > 1e-12:
            width = min(_PANEL_MAX, width0 + _PANEL_GROWTH * abs(x - center))
            x = min(x + width, limit) if direction > 0 else max(x - width, limit)
            edges.append(x)
    return np.unique(np.asarray(edges))


def _quadrature(edges: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Gauss-Legendre nodes and weights over the panels ``edges``."""
    nodes, weights = np.polynomial.legendre.leggauss(_GAUSS_NODES)
    left, right = edges[:-1, None], edges[1:, None]
    half = 0.5 * (right - left)
    return (left + half * (nodes + 1.0)).ravel(), (half * weights).ravel()


def rate_floor(alpha: float, mu: float, tol: float, horizon: int) -> float:
    """Smallest rate kept: dropped modes move the step response by < tol/100 over the horizon."""
    r_min = float(np.exp(min(0.0, np.log(mu) / alpha))) / horizon
    for _ in range(200):
        x, w = _quadrature(np.linspace(np.log(r_min) - 40.0, np.log(r_min), 41))
        r = np.exp(x)
        dropped = horizon * float(np.sum(w * r * stieltjes_density(alpha, mu, r)))
        if dropped < 1e-2 * tol:
            break
        r_min *= 0.1
    return r_min


def stieltjes_modes(
    alpha: float, mu: float, tol: float, horizon: int
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, float]:
    r"""Modes :math:`c_i/(s + r_i)` of :math:`\mu/(s^\alpha + \mu)` (time in samples).

    Args:
        alpha: Order, in (0, 1).
        mu: Normalised gain :math:`\lambda\,\Delta t^\alpha`.
        tol: Error allowed for the dropped slow modes (a hundredth of it is used).
        horizon: Samples over which the dropped modes are neglected.

    Returns:
        ``(r, c, r_fast, c_fast, fast_gain)``: rates below ``FAST_RATE`` and
        their residues, the quadrature rates above it and theirs (for the
        first-order hold's correction), and the exact DC gain
        :math:`\int_{FAST\_RATE}^\infty K(r)/r\,dr` of the fast part.
    """
    peak = np.log(mu) / alpha
    width0 = min(_PANEL_MAX, 0.5 * np.sin(alpha * np.pi) / alpha)
    lo = np.log(rate_floor(alpha, mu, tol, horizon))
    x, w = _quadrature(_breakpoints(lo, np.log(FAST_RATE), peak, width0))
    r = np.exp(x)
    c = w * r * stieltjes_density(alpha, mu, r)
    top = np.log(FAST_RATE) + 40.0 / (1.0 + alpha)
    xf, wf = _quadrature(_breakpoints(np.log(FAST_RATE), top, peak, width0))
    rf = np.exp(xf)
    cf = wf * rf * stieltjes_density(alpha, mu, rf)
    return r, c, rf, cf, dc_tail(alpha, mu, FAST_RATE)


__all__ = ["FAST_RATE", "rate_floor", "stieltjes_modes"]
