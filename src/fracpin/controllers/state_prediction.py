r"""The state now, from a state measured late and the torques held since (a Smith-type predictor).

A sensor that delivers at :math:`t_k` the state of :math:`t_{k-d}` leaves the
tracking law :math:`d\,\Delta t` behind: it brings the *measured* state onto
:math:`q_d(t_k)`, so the arm leads the desired motion by about
:math:`\dot q_d\,d\,\Delta t` (UR5, 1 kHz, one sample: 1.9 mrad RMS on the
worst joint, against 0.03 mrad without delay), and the adaptation's tracking
term integrates a late :math:`s`. The torques held over those :math:`d`
periods are known (:class:`~fracpin.controllers.torque_history.TorqueHistory`
keeps them), so :class:`StatePredictor` integrates forward dynamics over
them, from the measured state, one midpoint (RK2) step a period:

.. math::

    \hat x_{j+1} = \hat x_j + \Delta t\, f\big(\hat x_j + \tfrac{\Delta t}{2} f(\hat x_j, \tau_j),
    \tau_j\big),\qquad f(q, \dot q, \tau) = (\dot q,\ M^{-1}(\tau - h(q, \dot q))),

with :math:`f` the controller's model's dynamics, or any other forward
dynamics given as ``acceleration``: the composite controller gives the
adapted estimate's, :math:`\hat M^{-1}(\tau - \hat h)` from its regressor
(:meth:`~fracpin.controllers.adaptive_base.AdaptiveControllerBase.predict_acceleration`,
friction and armature included when identified), falling back on the model's
where the estimate's :math:`\hat M` is not positive definite. A relative
error :math:`\delta` of the dynamics moves the prediction by about
:math:`\delta\,\ddot q\,(d\Delta t)^2/2` in position and
:math:`\delta\,\ddot q\,d\Delta t` in velocity, against the full
:math:`\dot q\,d\Delta t` and :math:`\ddot q\,d\Delta t` without it. The
identification filters keep the measured state, paired with the torque that
produced it (their identity :math:`W\theta^* = y` does not depend on the
prediction).

It is an option (``CompositeAdaptiveController(predict_state=True)``), off by
default. Measured with the scenario table's setup (inertias off by up to
50 %, 1 ms late, 20 s, least squares with
:func:`~fracpin.studies.gains.delay_scaling`), tracking RMS of the worst joint
without prediction / with the nominal model's dynamics / with the estimate's:
UR5 1.94 / 0.37 / 0.034 mrad (0.028 mrad without delay; base-parameter error
0.0046 % / 0.012 % / 0.0015 %), Panda 1.8 / 7.9 / 0.94 mrad. With unknown
friction and rotor inertia too and the friction and armature columns
identified ("all together"), Panda diverges at 0.57 s with either prediction
(without it the run converges): early on, the estimate's friction is zero and
its light wrist bodies turn the torque errors into large false accelerations.
A prediction of the position alone (:math:`q + d\Delta t\,\dot q`) gave UR5
0.45 and Panda 1.9 mrad. Each prediction step costs two evaluations of the
estimate's dynamics (``nv + 2`` regressor calls each): the 20 s Panda run takes
about three times as long.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
import pinocchio as pin

from ..robots.robot import Robot
from ..types import FloatArray
from ..validation import positive_scalar

Acceleration = Callable[[FloatArray, FloatArray, FloatArray], "FloatArray | None"]
"""``acceleration(q, v, tau)``: the joint acceleration [rad/s^2], or None where it has none."""


class StatePredictor:
    """Predict ``(q, v)`` now from a late measurement and the torques held since.

    Args:
        robot: The controller's model (its dynamics; a private copy of its data).
        dt: Control period [s] (each torque is held that long).
        acceleration: The dynamics to predict with instead of the model's
            (e.g. the adapted estimate's); where it returns None, the model's.
    """

    def __init__(self, robot: Robot, dt: float, acceleration: Acceleration | None = None) -> None:
        self.model = robot.model
        self.data = self.model.createData()
        self.dt = positive_scalar(dt, "dt")
        self.nq, self.nv = int(self.model.nq), int(self.model.nv)
        self.acceleration = acceleration

    def _forward(self, q: FloatArray, v: FloatArray, tau: FloatArray) -> FloatArray:
        if self.acceleration is not None:
            a = self.acceleration(q, v, tau)
            if a is not None:
                return a
        return np.asarray(pin.aba(self.model, self.data, q, v, tau), dtype=float)

    def predict(
        self, q: FloatArray, v: FloatArray, torques: Sequence[FloatArray]
    ) -> tuple[FloatArray, FloatArray]:
        """Return the state after holding each of ``torques`` for ``dt``, from ``(q, v)``.

        Args:
            q: Measured configuration ``(nq,)`` (checked by the caller).
            v: Measured velocity ``(nv,)`` [rad/s or m/s].
            torques: Torques held since the measurement, oldest first, each ``(nv,)`` [N m].

        Returns:
            New arrays ``(q, v)`` (the inputs are not modified; no torque: copies).
        """
        model, h = self.model, self.dt
        q, v = np.array(q, dtype=float), np.array(v, dtype=float)
        for tau in torques:
            a = self._forward(q, v, tau)
            v_mid = v + 0.5 * h * a
            q_mid = pin.integrate(model, q, 0.5 * h * v)
            a_mid = self._forward(q_mid, v_mid, tau)
            q = pin.integrate(model, q, h * v_mid)
            v = v + h * a_mid
        return np.asarray(q, dtype=float), np.asarray(v, dtype=float)


__all__ = ["StatePredictor"]
