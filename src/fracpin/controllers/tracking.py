r"""Tracking errors, sliding variable and reference motion of Slotine and Li.

For a desired motion :math:`(q_d, \dot q_d, \ddot q_d)` and a gain
:math:`\Lambda \succ 0`,

.. math::

    e = q \ominus q_d,\quad \dot e = \dot q - \dot q_d,\quad
    s = \dot e + \Lambda e,\quad
    \dot q_r = \dot q_d - \Lambda e,\quad
    \ddot q_r = \ddot q_d - \Lambda \dot e,

so that :math:`s = \dot q - \dot q_r`. The error :math:`q \ominus q_d` is
Pinocchio's ``difference(q_d, q)``: it lives in the tangent space and is
right for continuous joints (stored as cos/sin pairs), where ``q - q_d`` is
not even the right size.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..robots.robot import Robot
from ..types import FloatArray
from ..validation import as_gain, as_vector

_F64 = np.dtype(np.float64)


@dataclass
class TrackingState:
    r"""Errors and reference motion at one sample.

    Attributes:
        q: Measured configuration, shape (nq,).
        v: Measured velocity, shape (nv,) [rad/s].
        e: Position error :math:`q \ominus q_d`, shape (nv,) [rad].
        e_dot: Velocity error :math:`\dot q - \dot q_d`, shape (nv,) [rad/s].
        s: Sliding variable, shape (nv,) [rad/s].
        v_r: Reference velocity :math:`\dot q_r`, shape (nv,) [rad/s].
        a_r: Reference acceleration :math:`\ddot q_r`, shape (nv,) [rad/s^2].
        halves: :math:`(\dot q + \dot q_r)/2` and :math:`(\dot q - \dot q_r)/2`, shape
            (2, nv), the velocities of the Slotine–Li regressor's polarisation, when
            the compiled surface computed them (else ``None``).
    """

    q: FloatArray
    v: FloatArray
    e: FloatArray
    e_dot: FloatArray
    s: FloatArray
    v_r: FloatArray
    a_r: FloatArray
    halves: FloatArray | None = None


@numba.njit("i8(f8[:], f8[:], f8[:], f8[:], f8[:], f8[::1], f8[:, ::1])", cache=True, nogil=True)
def surface_kernel(
    q: FloatArray,
    v: FloatArray,
    q_d: FloatArray,
    v_d: FloatArray,
    a_d: FloatArray,
    lam: FloatArray,
    out: FloatArray,
) -> int:
    """Rows of ``out``: e, e_dot, s, v_r, a_r with a diagonal gain ``lam`` (vector space).

    The same elementwise arithmetic as :meth:`SlidingSurface._compute`; rows 5
    and 6 (if ``out`` has them): ``0.5 * (v + v_r)`` and ``0.5 * (v - v_r)``, as
    :meth:`~fracpin.regressors.regressor.Regressor.slotine_li_trusted` computes them.
    Returns 0, 1 if a size is wrong, 2 if ``s`` or ``a_r`` is not finite.
    """
    n = lam.size
    halves = out.shape[0] >= 7
    if q.size != n or v.size != n or q_d.size != n or v_d.size != n or a_d.size != n:
        return 1
    total = 0.0
    for i in range(n):
        e = q[i] - q_d[i]
        e_dot = v[i] - v_d[i]
        lam_e = lam[i] * e
        s = e_dot + lam_e
        a_r = a_d[i] - lam[i] * e_dot
        out[0, i] = e
        out[1, i] = e_dot
        out[2, i] = s
        v_r = v_d[i] - lam_e
        out[3, i] = v_r
        out[4, i] = a_r
        if halves:
            out[5, i] = 0.5 * (v[i] + v_r)
            out[6, i] = 0.5 * (v[i] - v_r)
        total += s * s + a_r * a_r
    return 0 if np.isfinite(total) else 2


@numba.njit(
    "b1(f8[:, :], f8[::1], f8[:, ::1], f8[:], f8[:], f8[::1], f8[::1])", cache=True, nogil=True
)
def feedback_torque(
    Y: FloatArray,
    theta: FloatArray,
    KD: FloatArray,
    s: FloatArray,
    a_r: FloatArray,
    armature: FloatArray,
    tau: FloatArray,
) -> bool:
    r"""Write :math:`\tau = Y\hat\theta - K_D s\;(+ I_a \ddot q_r)` to ``tau``; False: not finite.

    One compiled pass for what numpy does in five calls; the sums run in
    index order (numpy's BLAS may group them otherwise: the same to rounding).

    Args:
        Y: Slotine–Li regressor ``(nv, dim)``.
        theta: Estimate ``(dim,)``.
        KD: Damping gain ``(nv, nv)``.
        s: Sliding variable ``(nv,)``.
        a_r: Reference acceleration ``(nv,)``.
        armature: Known rotor inertias ``(nv,)``, or empty for none.
        tau: Output ``(nv,)`` [N m].

    Returns:
        Whether the torque and the estimate are finite.
    """
    nv, dim = Y.shape
    total = 0.0
    for a in range(dim):
        total += theta[a] * theta[a]
    for i in range(nv):
        value = 0.0
        for a in range(dim):
            value += Y[i, a] * theta[a]
        damping = 0.0
        for j in range(nv):
            damping += KD[i, j] * s[j]
        value -= damping
        if armature.size:
            value += armature[i] * a_r[i]
        tau[i] = value
        total += value * value
    return bool(np.isfinite(total))


class SlidingSurface:
    r"""Computes :class:`TrackingState` for a robot and a gain :math:`\Lambda`.

    Args:
        robot: Robot whose ``difference`` defines the position error.
        Lambda: Sliding-surface gain (scalar, vector or SPD matrix) [1/s].
    """

    def __init__(self, robot: Robot, Lambda: ArrayLike) -> None:
        self.robot = robot
        self.nq = int(robot.nq)
        self.nv = int(robot.nv)
        self.Lambda = as_gain(Lambda, self.nv, "Lambda")
        off_diagonal = self.Lambda - np.diag(np.diag(self.Lambda))
        self._diagonal: FloatArray | None = (
            np.diag(self.Lambda).copy() if not np.any(off_diagonal) else None
        )
        # nq == nv: every joint is a vector space (revolute with limits, prismatic),
        # where pin.difference is the plain difference.
        self._euclidean = self.nq == self.nv
        self._model = robot.model
        # vector space and diagonal gain: one compiled call (surface_kernel)
        self._compiled = self._euclidean and self._diagonal is not None

    def _lam(self, x: FloatArray) -> FloatArray:
        if self._diagonal is not None:
            return self._diagonal * x
        return self.Lambda @ x

    def check(
        self, q: ArrayLike, v: ArrayLike, q_d: ArrayLike, v_d: ArrayLike, a_d: ArrayLike
    ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]:
        """Validate the five sampled inputs (shape, type and finiteness).

        Raises:
            DimensionError: A wrong shape (the message names the argument).
            NonFiniteError: NaN or infinity (the message names the argument).
        """
        names = ("q", "v", "q_d", "v_d", "a_d")
        sizes = (self.nq, self.nv, self.nq, self.nv, self.nv)
        checked = [
            as_vector(array, size, name)
            for array, size, name in zip((q, v, q_d, v_d, a_d), sizes, names, strict=True)
        ]
        return checked[0], checked[1], checked[2], checked[3], checked[4]

    def _well_formed(self, *arrays: ArrayLike) -> bool:
        """Cheap test: float64 vectors of the right sizes (values not inspected)."""
        q, v, q_d, v_d, a_d = arrays
        nq, nv = (self.nq,), (self.nv,)
        for array, shape in ((q, nq), (v, nv), (q_d, nq), (v_d, nv), (a_d, nv)):
            if not (type(array) is np.ndarray and array.dtype == _F64 and array.shape == shape):
                return False
        return True

    def __call__(
        self, q: ArrayLike, v: ArrayLike, q_d: ArrayLike, v_d: ArrayLike, a_d: ArrayLike
    ) -> TrackingState:
        """Return the errors and reference motion for one sample (inputs validated).

        Fast path: for well-formed float vectors, finiteness is tested once on
        the results (a NaN or infinity in any input reaches ``s`` or ``a_r``);
        only when that test fails are the inputs checked one by one, so the
        error names the culprit. On a vector space with a diagonal gain the
        fast path is one compiled call, with the same arithmetic.
        """
        if self._compiled:
            rows = np.empty((7, self.nv))
            try:
                status = surface_kernel(q, v, q_d, v_d, a_d, self._diagonal, rows)  # type: ignore[arg-type]
            except TypeError:  # not float64 vectors: the checked path below
                status = 1
            if status == 0:
                e, e_dot, s, v_r, a_r = rows[:5]
                return TrackingState(q, v, e, e_dot, s, v_r, a_r, rows[5:])  # type: ignore[arg-type]
        elif self._well_formed(q, v, q_d, v_d, a_d):
            ref = self._compute(q, v, q_d, v_d, a_d)  # type: ignore[arg-type]
            if math.isfinite(ref.s @ ref.s + ref.a_r @ ref.a_r):
                return ref
        return self._compute(*self.check(q, v, q_d, v_d, a_d))

    def _compute(
        self, q: FloatArray, v: FloatArray, q_d: FloatArray, v_d: FloatArray, a_d: FloatArray
    ) -> TrackingState:
        e = q - q_d if self._euclidean else pin.difference(self._model, q_d, q)
        e_dot = v - v_d
        lam_e = self._lam(e)
        return TrackingState(
            q=q,
            v=v,
            e=e,
            e_dot=e_dot,
            s=e_dot + lam_e,
            v_r=v_d - lam_e,
            a_r=a_d - self._lam(e_dot),
        )


__all__ = ["SlidingSurface", "TrackingState", "feedback_torque", "surface_kernel"]
