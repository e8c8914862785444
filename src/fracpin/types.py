r"""The shared types at the bottom of the layers: array aliases and the protocols.

Every layer imports these from here, and none defines them again:

- :data:`FloatArray`, :data:`Triple`, :data:`Diagnostics`: array aliases;
- :class:`RobotLike`: what the simulator needs of a robot model;
- :class:`Trajectory`: any callable ``t -> (q_d, v_d, a_d)``;
- :class:`Controller`: what the simulator (or a user's own loop) needs of a controller.

The controller protocol.

A controller is sampled every control period: it is given the time, the
measured state and the desired trajectory at that instant, and returns the
torque to hold until the next sample. It never takes a joint acceleration.

Every controller exposes, after each :meth:`Controller.update`:

- :attr:`Controller.theta`: its current parameter estimate (for a
  non-adaptive controller, an empty array);
- :attr:`Controller.diagnostics`: a dict of copies of the quantities of the
  last step. Keys (each present when it applies):

  ``"e"``
      Position error :math:`e = q \\ominus q_d` (``robot.difference(q_d, q)``), shape (nv,) [rad].
  ``"s"``
      Sliding variable :math:`s = \\dot e + \\Lambda e`, shape (nv,) [rad/s].
  ``"e_i"``
      Identification error :math:`W\\hat\theta - y` of the order in use, shape (nv,) [N m].
  ``"pe"``
      Persistent-excitation measure per filter order, shape (n_orders,).
  ``"alpha"``
      Fractional order in use (float).
  ``"order_index"``
      Index of the order in use in the bank (float).
  ``"theta_error"``
      :math:`\\hat\theta - \theta^*` when the true parameters were given, shape (dim,).
  ``"V"``
      Lyapunov function :math:`\tfrac12 s^T M s + \tfrac12 \tilde\theta^T P^{-1}\tilde\theta`
      when the true parameters were given (float).

Example:
    >>> tau = controller.update(t, q, v, q_d, v_d, a_d)   # hold tau until t + dt
    >>> controller.theta, controller.diagnostics["s"]
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
Triple = tuple[FloatArray, FloatArray, FloatArray]
Diagnostics = dict[str, FloatArray | float]


class RobotLike(Protocol):
    """What :func:`~fracpin.simulate` needs of a robot (:class:`fracpin.Robot` has it)."""

    nq: int
    nv: int

    def forward_dynamics(self, q: FloatArray, v: FloatArray, tau: FloatArray) -> FloatArray:
        """Joint acceleration [rad/s²] under the torque ``tau`` [N·m]."""
        ...

    def integrate(self, q: FloatArray, v: FloatArray) -> FloatArray:
        """Configuration reached from ``q`` along ``v`` in unit time."""
        ...

    def difference(self, q0: FloatArray, q1: FloatArray) -> FloatArray:
        """Tangent vector from ``q0`` to ``q1``."""
        ...

    def mass_matrix(self, q: FloatArray) -> FloatArray:
        """Joint-space inertia matrix [kg·m²]."""
        ...


@runtime_checkable
class Trajectory(Protocol):
    """Anything that maps a time [s] to ``(q_d, v_d, a_d)``, each of shape ``(n,)``."""

    def __call__(self, t: float) -> Triple:
        """Return desired position, velocity and acceleration at time ``t`` [s]."""
        ...


@runtime_checkable
class Controller(Protocol):
    """What the simulator (or a user's own loop) needs from a controller."""

    @property
    def theta(self) -> FloatArray:
        """Current parameter estimate (a copy); empty for non-adaptive controllers."""
        ...

    @property
    def diagnostics(self) -> Diagnostics:
        """Quantities of the last :meth:`update` (copies), keyed as in the module docstring."""
        ...

    def reset(self) -> None:
        """Return to the state the controller had when it was built."""
        ...

    def update(
        self,
        t: float,
        q: ArrayLike,
        v: ArrayLike,
        q_d: ArrayLike,
        v_d: ArrayLike,
        a_d: ArrayLike,
    ) -> FloatArray:
        """Return the torque to apply from ``t`` until the next sample.

        Args:
            t: Time of the sample [s].
            q: Measured configuration, shape (nq,).
            v: Measured joint velocity, shape (nv,) [rad/s].
            q_d: Desired configuration, shape (nq,).
            v_d: Desired velocity, shape (nv,) [rad/s].
            a_d: Desired acceleration, shape (nv,) [rad/s^2].

        Returns:
            Joint torque, shape (nv,) [N m].
        """
        ...


__all__ = ["Controller", "Diagnostics", "FloatArray", "RobotLike", "Trajectory", "Triple"]
