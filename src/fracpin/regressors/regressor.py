r"""Exact dynamic regressors: torque, Slotine–Li, momentum and beta.

For a robot with standard parameters :math:`\pi` (10 per body, Pinocchio
order), every term of the rigid-body dynamics is linear in :math:`\pi`:

- ``torque(q, v, a)``: :math:`Y\pi = M(q)a + C(q,v)v + g(q)`
  (Pinocchio's ``computeJointTorqueRegressor``);
- ``slotine_li(q, v, vr, ar)``: :math:`Y\pi = M a_r + C(q,v) v_r + g`.
  Pinocchio's :math:`C` is Christoffel-consistent, so
  :math:`\Gamma(u, w) = C(q,u)w` is symmetric bilinear and
  :math:`\Gamma(\tfrac{v+v_r}2, \tfrac{v+v_r}2) - \Gamma(\tfrac{v-v_r}2,
  \tfrac{v-v_r}2) = \Gamma(v, v_r)`: two calls,
  :math:`Y(q, \tfrac{v+v_r}2, a_r) - Y_0(q, \tfrac{v-v_r}2, 0)` (``Y_0``:
  without gravity), exact;
- ``momentum(q, v)``: :math:`Y\pi = M(q)v = Y_0(q, 0, v)`;
- ``beta(q, v)``: :math:`Y\pi = C(q,v)^T v - g(q)`, so that
  :math:`\tau = \dot p - \beta` with :math:`p = Mv`.

The beta regressor uses :math:`C^T v = \partial T/\partial q` with
:math:`T = \tfrac12 \sum_b V_b \cdot I_b V_b`:
:math:`(C^T v)_k = \sum_b (\partial V_b/\partial q_k) \cdot (I_b V_b)`, where
:math:`\partial V_b/\partial q_k` (body frame) is Pinocchio's
``getJointVelocityDerivatives`` (for a tree it is :math:`V_{\lambda(k)} \times
S_k`, the rate of change of joint *k*'s axis, for every body that joint *k*
moves) and the momentum :math:`I_b V_b` of each body is linear in its
parameters (``jointBodyRegressor`` after a pass at :math:`(q, 0, v)`).

Armature is a known term, not a parameter: add ``robot.armature * a`` (or
``* v`` for the momentum) to ``Y @ pi`` to match
:meth:`fracpin.robots.robot.Robot.inverse_dynamics`.

Each :class:`Regressor` owns its Pinocchio ``Data``, so two regressors of the
same robot can be used from different threads.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..robots.robot import Robot, require_robot
from ..types import FloatArray
from ..validation import as_array, as_vector, check_finite

_F64 = np.dtype(np.float64)


class Regressor:
    """Exact regressors of a robot's dynamics, each ``(nv, 10*nbodies)``.

    Args:
        robot: The robot (its kinematics matter, not its parameters).

    Attributes:
        robot: The robot.
        nparams: Number of standard parameters, ``10 * robot.nbodies``.
    """

    def __init__(self, robot: Robot) -> None:
        require_robot(robot, "Regressor")
        self.robot = robot
        self.nparams = 10 * robot.nbodies
        self._model = robot.model.copy()
        self._data = self._model.createData()
        self._model0 = robot.model.copy()
        self._model0.gravity = pin.Motion.Zero()
        self._data0 = self._model0.createData()
        self._nq, self._nv = robot.nq, robot.nv
        self._zero = np.zeros(robot.nv)
        self._bodies = list(enumerate(range(1, self._model.njoints)))
        # per-call scratch (each Regressor owns its own, like its Data)
        nbodies = robot.nbodies
        self._dV_dq = np.zeros((nbodies, 6, robot.nv))
        self._dV_dq_T = self._dV_dq.transpose(0, 2, 1)
        self._local = np.zeros((nbodies, 6, 10))

    # ------------------------------------------------------------ checking
    def _inputs(
        self, q: ArrayLike, *vectors: ArrayLike, names: tuple[str, ...]
    ) -> tuple[list[FloatArray], bool]:
        """Return the inputs as float vectors of the right sizes, and whether they are checked.

        Float64 numpy vectors of the right shapes take a fast path that does
        not look at the values (``False``): then :meth:`_finite` checks the
        result, since NaN and infinity propagate through Pinocchio's
        arithmetic. Anything else is converted and checked now (``True``).

        Raises:
            DimensionError: Wrong length.
            NonFiniteError: NaN or infinity (slow path).
        """
        nv = self._nv
        if type(q) is np.ndarray and q.dtype is _F64 and q.shape == (self._nq,):
            good = [q]
            for value in vectors:
                if not (type(value) is np.ndarray and value.dtype is _F64 and value.shape == (nv,)):
                    break
                good.append(value)
            else:
                return good, False
        out = [as_vector(q, self._nq, names[0])]
        for value, name in zip(vectors, names[1:], strict=True):
            out.append(as_vector(value, nv, name))
        return out, True

    @staticmethod
    def _finite(
        Y: FloatArray, inputs: list[FloatArray], checked: bool, names: tuple[str, ...]
    ) -> FloatArray:
        """Return ``Y``, after checking the inputs if ``Y`` is not finite (fast path)."""
        if checked or math.isfinite(Y.sum()):
            return Y
        for value, name in zip(inputs, names, strict=True):
            check_finite(value, name)
        return Y  # finite inputs, huge values: the result overflowed

    @staticmethod
    def _check_now(inputs: list[FloatArray], names: tuple[str, ...]) -> None:
        """Check finiteness before numpy arithmetic (which would warn on NaN)."""
        total = sum(float(value.dot(value)) for value in inputs)
        if not math.isfinite(total):
            for value, name in zip(inputs, names, strict=True):
                check_finite(value, name)

    # ------------------------------------------------------------ regressors
    def torque(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> FloatArray:
        r"""Return ``Y`` with :math:`Y\pi = M(q)a + C(q,v)v + g(q)`.

        Args:
            q: Configuration ``(nq,)``.
            v: Joint velocity ``(nv,)`` [rad/s or m/s].
            a: Joint acceleration ``(nv,)`` [rad/s^2 or m/s^2].
        """
        names = ("q", "v", "a")
        inputs, checked = self._inputs(q, v, a, names=names)
        Y = pin.computeJointTorqueRegressor(self._model, self._data, *inputs)
        return self._finite(Y, inputs, checked, names)

    def slotine_li(self, q: ArrayLike, v: ArrayLike, vr: ArrayLike, ar: ArrayLike) -> FloatArray:
        r"""Return ``Y`` with :math:`Y\pi = M(q)a_r + C(q,v)v_r + g(q)`.

        Args:
            q: Configuration ``(nq,)``.
            v: Joint velocity ``(nv,)``.
            vr: Reference velocity ``(nv,)`` (``v_d - Lambda e`` in Slotine–Li).
            ar: Reference acceleration ``(nv,)``.
        """
        names = ("q", "v", "vr", "ar")
        inputs, checked = self._inputs(q, v, vr, ar, names=names)
        Y = self.slotine_li_trusted(*inputs)
        return self._finite(Y, inputs, checked, names)

    def slotine_li_trusted(
        self, q: FloatArray, v: FloatArray, vr: FloatArray, ar: FloatArray
    ) -> FloatArray:
        """:meth:`slotine_li` without input checks: finite float64 vectors of the right sizes."""
        Y = pin.computeJointTorqueRegressor(self._model, self._data, q, 0.5 * (v + vr), ar)
        Y -= pin.computeJointTorqueRegressor(
            self._model0, self._data0, q, 0.5 * (v - vr), self._zero
        )
        return Y

    def momentum(self, q: ArrayLike, v: ArrayLike) -> FloatArray:
        r"""Return ``Y`` with :math:`Y\pi = M(q)v` (the generalized momentum, no armature)."""
        names = ("q", "v")
        inputs, checked = self._inputs(q, v, names=names)
        qq, vv = inputs
        Y = pin.computeJointTorqueRegressor(self._model0, self._data0, qq, self._zero, vv)
        return self._finite(Y, inputs, checked, names)

    def gravity(self, q: ArrayLike) -> FloatArray:
        r"""Return ``Y`` with :math:`Y\pi = g(q)`."""
        names = ("q",)
        inputs, checked = self._inputs(q, names=names)
        zero = self._zero
        Y = pin.computeJointTorqueRegressor(self._model, self._data, inputs[0], zero, zero)
        return self._finite(Y, inputs, checked, names)

    def beta(self, q: ArrayLike, v: ArrayLike) -> FloatArray:
        r"""Return ``Y`` with :math:`Y\pi = C(q,v)^T v - g(q)`.

        With :math:`p = M(q)v`, the dynamics read :math:`\tau = \dot p - \beta`,
        which needs no joint acceleration.
        """
        names = ("q", "v")
        inputs, checked = self._inputs(q, v, names=names)
        if not checked:
            self._check_now(inputs, names)
        qq, vv = inputs
        Y, _ = self._coriolis_transpose(qq, vv, with_momentum=False)
        zero = self._zero
        Y -= pin.computeJointTorqueRegressor(self._model, self._data, qq, zero, zero)
        return Y

    def momentum_beta(self, q: ArrayLike, v: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Return ``(momentum(q, v), beta(q, v))`` in one call, sharing the kinematics.

        The momentum regressor pass ``(q, 0, v)`` also leaves the body momenta
        that the beta regressor pairs with the velocity derivatives.
        """
        names = ("q", "v")
        inputs, checked = self._inputs(q, v, names=names)
        if not checked:
            self._check_now(inputs, names)
        return self.momentum_beta_trusted(*inputs)

    def momentum_beta_trusted(self, q: FloatArray, v: FloatArray) -> tuple[FloatArray, FloatArray]:
        """:meth:`momentum_beta` without input checks: finite float64 vectors of the right sizes."""
        beta, momentum = self._coriolis_transpose(q, v, with_momentum=True)
        assert momentum is not None
        zero = self._zero
        beta -= pin.computeJointTorqueRegressor(self._model, self._data, q, zero, zero)
        return momentum, beta

    def _coriolis_transpose(
        self, q: FloatArray, v: FloatArray, *, with_momentum: bool
    ) -> tuple[FloatArray, FloatArray | None]:
        """Regressor of ``C(q, v)^T v`` (see the module docstring), and of ``M v`` if asked."""
        model, data, zero = self._model0, self._data0, self._zero
        bodies, dV_dq, local = self._bodies, self._dV_dq, self._local
        derivatives, body_regressor = pin.getJointVelocityDerivatives, pin.jointBodyRegressor
        local_frame = pin.LOCAL
        # dV_b/dq in body b's frame: column k is Ad_b^-1 (V_parent(k) x S_k), zero
        # unless joint k moves body b.
        pin.computeForwardKinematicsDerivatives(model, data, q, v, zero)
        for i, b in bodies:
            dV_dq[i] = derivatives(model, data, b, local_frame)[0]
        # A pass at (q, 0, v) leaves data.v = 0 and data.a_gf[b] = V_b (body frame), so
        # that jointBodyRegressor(b) is the regressor of body b's momentum I_b V_b.
        if with_momentum:
            momentum = pin.computeJointTorqueRegressor(model, data, q, zero, v)
        else:
            momentum = None
            pin.rnea(model, data, q, zero, v)
        for i, b in bodies:
            local[i] = body_regressor(model, data, b)
        out = np.empty((self._nv, self.nparams))
        # out[:, 10 b : 10 b + 10] = dV_b/dq^T (I_b V_b regressor), all bodies in one matmul
        np.matmul(self._dV_dq_T, local, out=out.reshape(self._nv, -1, 10).transpose(1, 0, 2))
        return out, momentum

    # ---------------------------------------------------------------- batch
    def torque_batch(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> FloatArray:
        """Batch form of :meth:`torque`: ``(N, nq), (N, nv), (N, nv) -> (N, nv, nparams)``."""
        return self._batch(self.torque, q, v, a, names=("q", "v", "a"))

    def slotine_li_batch(
        self, q: ArrayLike, v: ArrayLike, vr: ArrayLike, ar: ArrayLike
    ) -> FloatArray:
        """Batch form of :meth:`slotine_li` over N samples -> ``(N, nv, nparams)``."""
        return self._batch(self.slotine_li, q, v, vr, ar, names=("q", "v", "vr", "ar"))

    def momentum_batch(self, q: ArrayLike, v: ArrayLike) -> FloatArray:
        """Batch form of :meth:`momentum` over N samples -> ``(N, nv, nparams)``."""
        return self._batch(self.momentum, q, v, names=("q", "v"))

    def beta_batch(self, q: ArrayLike, v: ArrayLike) -> FloatArray:
        """Batch form of :meth:`beta` over N samples -> ``(N, nv, nparams)``."""
        return self._batch(self.beta, q, v, names=("q", "v"))

    def _batch(
        self,
        function: Callable[..., FloatArray],
        q: ArrayLike,
        *vectors: ArrayLike,
        names: tuple[str, ...],
    ) -> FloatArray:
        qs = as_array(q, (None, self._nq), names[0])
        count = qs.shape[0]
        rest = [
            as_array(value, (count, self._nv), name)
            for value, name in zip(vectors, names[1:], strict=True)
        ]
        out = np.empty((count, self._nv, self.nparams))
        for i in range(count):
            out[i] = function(qs[i], *(r[i] for r in rest))
        return out

    # ------------------------------------------------------------ known terms
    def armature_torque(self, a: ArrayLike) -> FloatArray:
        """Return the known armature torque ``armature * a`` ``(nv,)`` [N m or N]."""
        return self.robot.armature * as_vector(a, self._nv, "a")

    def __repr__(self) -> str:
        return f"Regressor({self.robot.name!r}, nparams={self.nparams})"


__all__ = ["Regressor"]
