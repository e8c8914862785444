r"""The state now, from a state measured late and the torques held since (a Smith-type predictor).

A sensor that delivers at :math:`t_k` the state of :math:`t_{k-d}` leaves the
tracking law :math:`d\,\Delta t` behind: it brings the *measured* state onto
:math:`q_d(t_k)`, so the arm leads the desired motion by about
:math:`\dot q_d\,d\,\Delta t` (UR5, 1 kHz, one sample: 1.9 mrad RMS on the
worst joint, against 0.03 mrad without delay), and the adaptation's tracking
term integrates a late :math:`s`. The torques held over those :math:`d`
periods are known (:class:`~fracpin.controllers.torque_history.TorqueHistory`
keeps them), so :class:`StatePredictor` integrates the model's forward
dynamics over them, from the measured state, one midpoint (RK2) step a
period:

.. math::

    \hat x_{j+1} = \hat x_j + \Delta t\, f\big(\hat x_j + \tfrac{\Delta t}{2} f(\hat x_j, \tau_j),
    \tau_j\big),\qquad f(q, \dot q, \tau) = (\dot q,\ M^{-1}(\tau - C\dot q - g)),

with :math:`M, C, g` of the controller's model (its URDF inertias and known
armature; not the adapted estimate, which lives in base coordinates and is no
Pinocchio model). Over a few periods a model error :math:`\delta` moves the
prediction by about :math:`\delta\,\ddot q\,(d\Delta t)^2/2` in position and
:math:`\delta\,\ddot q\,d\Delta t` in velocity, against the full
:math:`\dot q\,d\Delta t` and :math:`\ddot q\,d\Delta t` without it. The
identification filters keep the measured state, paired with the torque that
produced it (their identity :math:`W\theta^* = y` does not depend on the
prediction).

It is an option (``CompositeAdaptiveController(predict_state=True)``), off by
default, because the prediction is only as good as the model's dynamics.
Measured with the scenario table's setup (model inertias off by up to 50 %,
1 ms late, 20 s, least squares with :func:`~fracpin.studies.gains.delay_scaling`):
on UR5 the tracking RMS falls from 1.94 to 0.37 mrad (identification unchanged
to 0.01 %); on Panda it rises from 1.8 to 7.9 mrad, and with friction and
rotor inertia as well ("all together") the run with friction and armature
columns diverges at 0.58 s: the nominal gravity and inertia errors of its
light wrist bodies, divided by their small inertias, are large fake
accelerations over the prediction horizon. A position-only prediction
(:math:`q + d\Delta t\,\dot q`) did not help Panda either (1.9 mrad).
With an accurate model the prediction removes the delay's lead entirely
(tests: tracking error as without delay, within 10 %).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from ..robots.robot import Robot
from ..types import FloatArray
from ..validation import positive_scalar


class StatePredictor:
    """Predict ``(q, v)`` now from a late measurement and the torques held since.

    Args:
        robot: The controller's model (its dynamics; a private copy of its data).
        dt: Control period [s] (each torque is held that long).
    """

    def __init__(self, robot: Robot, dt: float) -> None:
        self.model = robot.model
        self.data = self.model.createData()
        self.dt = positive_scalar(dt, "dt")
        self.nq, self.nv = int(self.model.nq), int(self.model.nv)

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
        model, data, h = self.model, self.data, self.dt
        q, v = np.array(q, dtype=float), np.array(v, dtype=float)
        for tau in torques:
            a = pin.aba(model, data, q, v, tau)
            v_mid = v + 0.5 * h * a
            q_mid = pin.integrate(model, q, 0.5 * h * v)
            a_mid = pin.aba(model, data, q_mid, v_mid, tau)
            q = pin.integrate(model, q, h * v_mid)
            v = v + h * a_mid
        return np.asarray(q, dtype=float), np.asarray(v, dtype=float)


__all__ = ["StatePredictor"]
