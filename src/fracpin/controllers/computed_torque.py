r"""Slotine and Li's control law with the model's own parameters (no adaptation).

.. math::

    \tau = M(q)\,\ddot q_r + C(q, \dot q)\,\dot q_r + g(q) - K_D s .

If the model equals the plant, the closed loop is
:math:`M \dot s + (C + K_D) s = 0`: :math:`s \to 0` and then
:math:`\dot e = -\Lambda e`, i.e. the error decays as :math:`e^{-\Lambda t}`.
This is the non-adaptive baseline of the adaptive controllers (their torque
with :math:`\hat\theta = \theta^*`).

It is *not* the paper's eq. (14), the classical computed torque
:math:`\tau = M(\ddot q_d - 2\Lambda\dot e - \Lambda^2 e) + C\dot q + g`,
which cancels :math:`C\dot q` and places the error's poles at
:math:`-\Lambda` (double) by feedback linearisation; the law here uses
:math:`C\dot q_r` (the passivity-based form the adaptive laws need) and
damps :math:`s` with :math:`K_D`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..robots.robot import Robot, require_robot
from ..types import Diagnostics, FloatArray
from ..validation import as_gain
from .tracking import SlidingSurface


class ComputedTorqueController:
    r"""Slotine and Li's tracking law with the model's parameters (no adaptation).

    Args:
        robot: Model used by the controller (its own inertial parameters).
        Lambda: Sliding-surface gain :math:`\Lambda` (scalar, vector or SPD matrix) [1/s].
        KD: Damping gain :math:`K_D` (scalar, vector or SPD matrix) [N m s/rad].

    Example:
        >>> ctrl = ComputedTorqueController(robot, Lambda=20.0, KD=300.0)
        >>> tau = ctrl.update(t, q, v, q_d, v_d, a_d)
    """

    def __init__(self, robot: Robot, Lambda: ArrayLike, KD: ArrayLike) -> None:
        self.robot = require_robot(robot, "ComputedTorqueController")
        self.surface = SlidingSurface(robot, Lambda)
        self.Lambda = self.surface.Lambda
        self.KD = as_gain(KD, robot.nv, "KD")
        self._last: Diagnostics = {}

    @property
    def theta(self) -> FloatArray:
        """Empty: this controller estimates no parameters."""
        return np.zeros(0)

    @property
    def diagnostics(self) -> Diagnostics:
        """``e`` and ``s`` of the last step (copies)."""
        return dict(self._last)

    def reset(self) -> None:
        """Forget the last step (the controller has no other state)."""
        self._last = {}

    def update(
        self,
        t: float,
        q: ArrayLike,
        v: ArrayLike,
        q_d: ArrayLike,
        v_d: ArrayLike,
        a_d: ArrayLike,
    ) -> FloatArray:
        r"""Return :math:`M\ddot q_r + C\dot q_r + g - K_D s` [N m] (see :class:`Controller`)."""
        ref = self.surface(q, v, q_d, v_d, a_d)
        robot = self.robot
        tau = (
            robot.mass_matrix(ref.q) @ ref.a_r
            + robot.coriolis_matrix(ref.q, ref.v) @ ref.v_r
            + robot.gravity(ref.q)
            - self.KD @ ref.s
        )
        self._last = {"e": ref.e.copy(), "s": ref.s.copy()}
        return np.asarray(tau, dtype=float)


__all__ = ["ComputedTorqueController"]
