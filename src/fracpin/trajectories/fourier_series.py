r"""The finite Fourier series per joint (Swevers et al., 1997), for excitation.

Its coefficients are what :func:`~fracpin.identification.optimize_excitation`
optimises; the motion is periodic with period ``1 / base_frequency`` and, with
``at_rest=True``, starts and ends every period at rest.

Example:
    >>> traj = FourierSeries(a=[[0.5, 0.2]], b=[[0.1, -0.3]], base_frequency=0.2, at_rest=True)
    >>> Q, V, A = traj(np.linspace(0.0, 5.0, 101))   # (101, 1) each
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..errors import DimensionError
from ..types import FloatArray, Triple
from ..validation import as_vector, positive_scalar
from .joint_trajectory import JointTrajectory, as_floats

__all__ = ["FourierSeries"]


def _per_joint(value: ArrayLike, n: int, name: str) -> FloatArray:
    """A scalar or ``(n,)`` joint-angle vector as ``(n,)``, or a :class:`DimensionError`."""
    array = np.asarray(value, dtype=float)
    if array.size != 1 and array.shape != (n,):
        raise DimensionError(
            f"{name} must be a scalar or have one angle per joint ({n},), got shape"
            f" {array.shape}; for a robot with continuous joints give angles (robot.nv"
            " entries, e.g. np.zeros(robot.nv), not robot.neutral() of robot.nq entries)"
            " and wrap the series in ManifoldTrajectory(series, robot)",
            name=name,
            expected=(n,),
            got=array.shape,
        )
    return as_vector(np.broadcast_to(array, (n,)), n, name)


class FourierSeries(JointTrajectory):
    r"""Finite Fourier series per joint (Swevers et al., 1997), for excitation.

    .. math::
        q_i(t) = q_{0,i} + \sum_{l=1}^{L} \frac{a_{il}}{\omega_f l} \sin(\omega_f l t)
                 - \frac{b_{il}}{\omega_f l} \cos(\omega_f l t),
        \qquad \omega_f = 2\pi f_0

    so that :math:`\dot q_i = \sum_l a_{il} \cos(\omega_f l t) + b_{il} \sin(\omega_f l t)`.
    The motion is periodic with period ``1 / base_frequency``.

    With ``at_rest=True`` the first harmonic is set from the others so that
    :math:`\dot q(0) = \ddot q(0) = 0`
    (:math:`a_{i1} = -\sum_{l>1} a_{il}`, :math:`b_{i1} = -\sum_{l>1} l\, b_{il}`): the
    motion then starts and ends (every period) at rest. ``start`` sets
    :math:`q_{0}` so that :math:`q(0) =` ``start`` (it overrides ``offset``).

    Args:
        a: Sine coefficients :math:`a_{il}` [rad/s], shape ``(n, L)``.
        b: Cosine coefficients :math:`b_{il}` [rad/s], shape ``(n, L)``.
        base_frequency: :math:`f_0` [Hz], > 0.
        offset: :math:`q_{0,i}` [rad], scalar or ``(n,)``.
        at_rest: Enforce rest at ``t = 0`` (and at every period).
        start: Position at ``t = 0`` [rad], scalar or ``(n,)``; None keeps ``offset``.
    """

    def __init__(
        self,
        a: ArrayLike,
        b: ArrayLike,
        base_frequency: float,
        offset: ArrayLike = 0.0,
        *,
        at_rest: bool = False,
        start: ArrayLike | None = None,
    ) -> None:
        a_arr = np.array(as_floats(a, "a"), ndmin=2)
        b_arr = np.array(as_floats(b, "b"), ndmin=2)
        if a_arr.ndim != 2 or a_arr.shape != b_arr.shape:
            raise DimensionError(
                f"a and b must both have shape (n, L), got {a_arr.shape} and {b_arr.shape}",
                name="b",
                expected=a_arr.shape,
                got=b_arr.shape,
            )
        self.n, self.harmonics = a_arr.shape
        a_arr = as_vector(a_arr.ravel(), a_arr.size, "a").reshape(self.n, -1)
        b_arr = as_vector(b_arr.ravel(), b_arr.size, "b").reshape(self.n, -1)
        self.base_frequency = positive_scalar(base_frequency, "base_frequency")
        self.omega = 2.0 * np.pi * self.base_frequency
        self.period = 1.0 / self.base_frequency
        self.l = np.arange(1, self.harmonics + 1, dtype=float)
        if at_rest:
            a_arr[:, 0] = -a_arr[:, 1:].sum(axis=1)
            b_arr[:, 0] = -(b_arr[:, 1:] * self.l[1:]).sum(axis=1)
        self.a, self.b = a_arr, b_arr
        self.at_rest = at_rest
        self.offset = _per_joint(offset, self.n, "offset")
        if start is not None:
            q_start = _per_joint(start, self.n, "start")
            self.offset = q_start + (self.b / (self.omega * self.l)).sum(axis=1)

    def evaluate(self, t: FloatArray) -> Triple:
        """Return ``(Q, V, A)``, each ``(N, n)``, at the ``N`` times ``t`` [s]."""
        wl = self.omega * self.l  # (L,)
        arg = np.multiply.outer(t, wl)  # (N, L)
        s, c = np.sin(arg), np.cos(arg)
        q = self.offset + s @ (self.a / wl).T - c @ (self.b / wl).T
        v = c @ self.a.T + s @ self.b.T
        acc = -s @ (self.a * wl).T + c @ (self.b * wl).T
        return q, v, acc

    def __repr__(self) -> str:
        return (
            f"FourierSeries(n={self.n}, harmonics={self.harmonics},"
            f" base_frequency={self.base_frequency}, at_rest={self.at_rest})"
        )
