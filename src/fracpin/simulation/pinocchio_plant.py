r"""The Pinocchio plant: the robot's rigid-body dynamics, friction, rotor inertia, saturation.

:class:`PinocchioPlant` integrates

.. math::

    (M(q) + I_a)\,\ddot q + C(q, \dot q)\,\dot q + g(q)
        = \operatorname{sat}(\tau) - F_v \dot q - F_c \operatorname{sgn}_\varepsilon(\dot q)

with the articulated-body algorithm (``pinocchio.aba``, armature included)
and classical Runge–Kutta 4 steps on the joint manifold, the torque held
constant over each call to :meth:`PinocchioPlant.step` (zero-order hold).
:math:`\operatorname{sgn}_\varepsilon(v) = \tanh(v/\varepsilon)` with
``coulomb_smoothing`` :math:`\varepsilon` [rad/s] (``0``: the exact sign): by
default the model's own (:data:`~fracpin.regressors.joint_terms.COULOMB_SMOOTHING`,
:func:`~fracpin.regressors.joint_terms.friction_torque`), so that a controller
with the friction columns faces a plant of exactly its kind. Near rest the
smoothed friction acts as a damper of :math:`F_c/\varepsilon`: keep
``timestep`` :math:`\cdot F_c / (\varepsilon\,(M_{ii} + I_{a,i}))` below about 2.
:math:`\operatorname{sat}` clips each joint at its limit (``torque_limits``).
``engine="compiled"`` integrates the same equation with the same RK4
arithmetic in one compiled call a :meth:`PinocchioPlant.step`
(:func:`~fracpin.simulation.rk4_kernel.rk4_steps`; the articulated-body
algorithm of :mod:`~fracpin.simulation.dynamics_kernel`, within ~1e-14 of
``pinocchio.aba``), without the four Python→C++ calls a RK4 step.

Example:
    >>> plant = PinocchioPlant(robot, viscous=1.0, coulomb=0.5, armature=0.05,
    ...                        torque_limits=True, timestep=2e-4)
    >>> plant.reset(q0, v0)
    >>> applied = plant.step(tau, 1e-3)   # hold tau for 1 ms; returns the saturated torque
    >>> plant.q, plant.v
"""

from __future__ import annotations

import functools
from typing import Any, Literal

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..errors import ParameterError
from ..regressors.joint_terms import COULOMB_SMOOTHING, friction_torque
from ..robots.robot import Robot, require_robot
from ..types import FloatArray
from ..validation import as_vector, positive_scalar
from .dynamics_kernel import plant_table, work_array
from .plant import RK4Plant, joint_values, substep_count, torque_limit_vector
from .rk4_kernel import rk4_steps, stage_array

Engine = Literal["pinocchio", "compiled"]
ENGINES = ("pinocchio", "compiled")


class PinocchioPlant(RK4Plant):
    r"""The robot's rigid-body dynamics (Pinocchio), with joint friction, armature and saturation.

    Args:
        robot: The true robot (its inertial parameters are the plant's).
        viscous: Viscous friction :math:`F_v` [N·m·s/rad], a scalar or one a joint.
        coulomb: Coulomb friction :math:`F_c` [N·m], a scalar or one a joint.
        coulomb_smoothing: :math:`\varepsilon` [rad/s] of
            :math:`\operatorname{sgn}_\varepsilon(v) = \tanh(v/\varepsilon)` (default
            the model's, 0.01); ``0`` for the exact sign (discontinuous at rest).
        armature: Rotor inertia :math:`I_a` [kg·m²], a scalar or one a joint;
            default the robot's own (``robot.armature``).
        torque_limits: ``True`` saturates at the URDF effort limits
            (``robot.effort_limits``); or the limits [N·m], a scalar or one a joint.
        timestep: RK4 step [s]; ``None`` takes one step a control period.
        engine: ``"pinocchio"`` (``pinocchio.aba`` called from Python, four
            calls a step) or ``"compiled"`` (the same physics and RK4
            arithmetic, every substep of a :meth:`step` in one compiled call,
            :func:`~fracpin.simulation.rk4_kernel.rk4_steps` on
            :mod:`~fracpin.simulation.dynamics_kernel`; within ~1e-14 relative
            of ``"pinocchio"`` a step; revolute, continuous and prismatic joints only).

    Raises:
        ParameterError: Not a Robot; negative friction or armature; bad limits,
            timestep or engine; with ``engine="compiled"``, a joint it does not
            support (named).
        DimensionError: A vector of another size than ``robot.nv``.
    """

    def __init__(
        self,
        robot: Robot,
        *,
        viscous: ArrayLike = 0.0,
        coulomb: ArrayLike = 0.0,
        coulomb_smoothing: float = COULOMB_SMOOTHING,
        armature: ArrayLike | None = None,
        torque_limits: bool | ArrayLike = False,
        timestep: float | None = None,
        engine: Engine = "pinocchio",
    ) -> None:
        require_robot(robot, "PinocchioPlant")
        if engine not in ENGINES:
            raise ParameterError(
                f"engine must be one of {ENGINES}, got {engine!r}",
                name="engine", value=engine, expected=ENGINES,
            )  # fmt: skip
        self.engine: Engine = engine
        nv = int(robot.nv)
        self.viscous = joint_values(viscous, nv, "viscous")
        self.coulomb = joint_values(coulomb, nv, "coulomb")
        self.coulomb_smoothing = positive_scalar(
            coulomb_smoothing, "coulomb_smoothing", allow_zero=True
        )
        self.armature = joint_values(armature, nv, "armature", default=robot.armature)
        model = robot.model.copy()
        model.armature = self.armature.copy()
        data = model.createData()
        frictionless = not (np.any(self.viscous) or np.any(self.coulomb))

        def friction(v: FloatArray) -> FloatArray:
            # friction_torque's arithmetic in fewer calls; its "+ offset" (0) is left out:
            # x + 0.0 is x but for the sign of an exact zero, which tau - friction keeps equal
            smoothing = self.coulomb_smoothing
            sign = np.tanh(v * (1.0 / smoothing)) if smoothing else np.sign(v)
            return self.viscous * v + self.coulomb * sign

        def forward(q: FloatArray, v: FloatArray, tau: FloatArray) -> FloatArray:
            return pin.aba(model, data, q, v, tau - friction(v))

        def integrate(q: FloatArray, dq: FloatArray) -> FloatArray:
            return pin.integrate(model, q, dq)

        super().__init__(
            robot, timestep=timestep,
            forward=functools.partial(pin.aba, model, data) if frictionless else forward,
            integrate=None if robot.nq == robot.nv else integrate, fresh=True,
        )  # fmt: skip
        self.torque_limits = torque_limit_vector(torque_limits, robot.effort_limits)
        if engine == "compiled":
            self._model = model
            self._table = self._make_table()
            self._work, self._stages = work_array(self._table), stage_array(robot.nq, nv)
            self._periods: dict[float, tuple[float, int]] = {}
        self.reset(robot.neutral(), np.zeros(nv))

    def _make_table(self) -> FloatArray:
        """The compiled engine's table, with the torque limits of now."""
        self._limits = self.torque_limits
        return plant_table(
            self._model, self.armature, self.viscous, self.coulomb, self.coulomb_smoothing,
            self.torque_limits,
        )  # fmt: skip

    def step(self, tau: ArrayLike, duration: float) -> FloatArray:
        """:meth:`RK4Plant.step`; with ``engine="compiled"``, every substep in one call."""
        if self.engine == "pinocchio":
            return super().step(tau, duration)
        period = self._period(duration)
        table, work, stages, q, v = self._table, self._work, self._stages, self._q, self._v
        try:  # the kernel takes a contiguous float vector; it refuses a wrong or non-finite one
            done = rk4_steps(table, work, stages, q, v, tau, *period)  # type: ignore[arg-type]
        except TypeError:
            done = False
        if not done:  # convert, or raise the error that names the bad torque
            tau = np.ascontiguousarray(as_vector(tau, self.nv, "tau"))
            rk4_steps(table, work, stages, q, v, tau, *period)
        if self.torque_limits is None:
            return tau  # type: ignore[return-value]
        return stages[1, : self.nv].copy()

    def kernel_arrays(self, duration: float) -> tuple[Any, ...] | None:
        """What :func:`~fracpin.simulation.rk4_kernel.rk4_steps` needs for a ``duration``.

        For a caller that runs the steps in its own compiled loop
        (:mod:`~fracpin.simulation.compiled_run`).

        Returns:
            ``(table, work, stages, q, v, h, n)`` (``q`` and ``v``: the plant's state
            arrays, advanced in place by the kernel; ``n`` steps of ``h`` [s]), or
            ``None`` with the Pinocchio engine.
        """
        if self.engine != "compiled":
            return None
        h, n = self._period(duration)  # first: it may rebuild the table
        return (self._table, self._work, self._stages, self._q, self._v, h, n)

    def _period(self, duration: float) -> tuple[float, int]:
        """``(h, n)``: the compiled engine's ``n`` RK4 steps of ``h`` [s] in ``duration``.

        Rebuilds the engine's table first if ``torque_limits`` was set anew.
        """
        if self.torque_limits is not self._limits:  # set anew since: the table follows
            self._table = self._make_table()
        period = self._periods.get(duration)
        if period is None:
            n = substep_count(duration, self.timestep)
            period = self._periods[duration] = (duration / n, n)
        return period

    def __repr__(self) -> str:
        return (
            f"PinocchioPlant({self.name!r}, viscous={self.viscous.tolist()},"
            f" coulomb={self.coulomb.tolist()}, armature={self.armature.tolist()},"
            f" torque_limits={None if self.torque_limits is None else self.torque_limits.tolist()}"
            + (")" if self.engine == "pinocchio" else f", engine={self.engine!r})")
        )

    def friction_torque(self, v: ArrayLike) -> FloatArray:
        r"""Joint friction :math:`F_v v + F_c \operatorname{sgn}_\varepsilon(v)` [N·m] at ``v``."""
        return friction_torque(
            v, viscous=self.viscous, coulomb=self.coulomb, smoothing=self.coulomb_smoothing
        )

    def describe(self) -> dict[str, Any]:
        """The plant's settings, JSON-able (recorded in a run's metadata)."""
        return {
            **super().describe(),
            "kind": "pinocchio",
            "viscous": self.viscous.tolist(),
            "coulomb": self.coulomb.tolist(),
            "coulomb_smoothing": self.coulomb_smoothing,
            "armature": self.armature.tolist(),
            "engine": self.engine,
        }


__all__ = ["PinocchioPlant"]
