r"""The compiled plant: Pinocchio's physics (ABA, armature, friction, saturation) in one call.

:class:`CompiledPlant` integrates the equation of
:class:`~fracpin.simulation.pinocchio_plant.PinocchioPlant`,
:math:`(M + I_a)\ddot q + C\dot q + g = \operatorname{sat}(\tau) - F_v\dot q -
F_c\operatorname{sgn}_\varepsilon(\dot q)`, with the same RK4 arithmetic, every
substep of a control period in one compiled call
(:func:`~fracpin.simulation.rk4_kernel.rk4_steps` on the articulated-body algorithm of
:mod:`~fracpin.regressors.dynamics_kernel`). It checks itself against
``pinocchio.aba`` at seeded states when built, and keeps its state in a
:data:`PlantRecord`, which the simulator's compiled loop advances.

Example:
    >>> plant = fp.plants.CompiledPlant(robot, viscous=1.0, coulomb=0.5, torque_limits=True)
    >>> plant.reset(q0, v0)
    >>> applied = plant.step(tau, 1e-3)
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..errors import UnsupportedRobotError
from ..records import Record, record_type
from ..regressors.dynamics_kernel import forward_dynamics, plant_table, work_array
from ..regressors.joint_terms import COULOMB_SMOOTHING, friction_torque
from ..robots.robot import Robot, require_robot
from ..types import FloatArray
from ..validation import as_vector, is_kernel_vector, positive_scalar
from .plant import check_friction_step, joint_values, substep_count, torque_limit_vector
from .rk4_kernel import rk4_steps, stage_array

#: Relative agreement the compiled dynamics must reach with ``pinocchio.aba``.
SELF_CHECK_TOLERANCE = 1e-9

PlantRecord = record_type("PlantRecord", ("table", "work", "stages", "q", "v", "period"))
"""A compiled plant's state: the model's ``table`` (inertias, armature, friction, limits),
the ABA scratch ``work`` and RK4 ``stages`` (``stages[1, :nv]``: the torque applied), the
state ``q``, ``v`` and ``period`` ``[h, n]``: ``n`` RK4 steps of ``h`` [s] a control period."""


@numba.njit(cache=True)
def new_plant_record(
    table: FloatArray, work: FloatArray, stages: FloatArray, q: FloatArray, v: FloatArray,
    period: FloatArray,
) -> Record:  # fmt: skip
    """A :data:`PlantRecord` of these arrays (compiled constructor)."""
    return PlantRecord(table, work, stages, q, v, period)


@numba.njit(cache=True, nogil=True)
def plant_step(record: Record, tau: FloatArray) -> bool:
    """Hold ``tau`` [N·m] over one control period; ``record.stages[1, :nv]`` is what was applied.

    Returns:
        False, and nothing done, when ``tau`` has not ``nv`` finite entries.
    """
    period = record.period
    return rk4_steps(
        record.table, record.work, record.stages, record.q, record.v, tau, period[0],
        int(period[1]),
    )  # fmt: skip


class CompiledPlant:
    r"""The robot's rigid-body dynamics with friction, armature and saturation, compiled.

    Args:
        robot: The true robot (its inertial parameters are the plant's).
        viscous: Viscous friction :math:`F_v` [N·m·s/rad], a scalar or one a joint;
            default the robot's own (``robot.viscous``, its URDF's ``<dynamics damping>``).
        coulomb: Coulomb friction :math:`F_c` [N·m], a scalar or one a joint; default the
            robot's own (``robot.coulomb``, its URDF's ``<dynamics friction>``).
        coulomb_smoothing: :math:`\varepsilon` [rad/s] of :math:`\tanh(v/\varepsilon)`
            (default the model's); ``0`` for the exact sign.
        armature: Rotor inertia :math:`I_a` [kg·m²], a scalar or one a joint; default
            the robot's own.
        torque_limits: ``True`` saturates at the URDF effort limits; or the limits
            [N·m], a scalar or one a joint.
        timestep: RK4 step [s]; ``None`` takes one step a control period.

    Raises:
        ParameterError: Negative friction or armature; bad limits or timestep.
        UnsupportedRobotError: A joint the compiled dynamics do not model, or
            dynamics that differ from ``pinocchio.aba`` (named).
    """

    def __init__(
        self,
        robot: Robot,
        *,
        viscous: ArrayLike | None = None,
        coulomb: ArrayLike | None = None,
        coulomb_smoothing: float = COULOMB_SMOOTHING,
        armature: ArrayLike | None = None,
        torque_limits: bool | ArrayLike = False,
        timestep: float | None = None,
    ) -> None:
        require_robot(robot, type(self).__name__)
        self.robot = robot
        self.name = str(robot.name)
        self.nq, self.nv = int(robot.nq), int(robot.nv)
        self.viscous = joint_values(viscous, self.nv, "viscous", default=robot.viscous)
        self.coulomb = joint_values(coulomb, self.nv, "coulomb", default=robot.coulomb)
        self.coulomb_smoothing = positive_scalar(
            coulomb_smoothing, "coulomb_smoothing", allow_zero=True
        )
        self.armature = joint_values(armature, self.nv, "armature", default=robot.armature)
        self.timestep = None if timestep is None else positive_scalar(timestep, "timestep")
        self._model = robot.model.copy()
        self._model.armature = self.armature.copy()
        self._limits = torque_limit_vector(torque_limits, robot.effort_limits)
        self._table = self._make_table()
        self._check_against_pinocchio()
        self._q = np.asarray(robot.neutral(), dtype=float).copy()
        self._v = np.zeros(self.nv)
        self._period = np.array([0.0, 0.0])
        self._checked = 0.0  # the RK4 step last checked against the friction [s]
        self._stages = stage_array(self.nq, self.nv)
        self.record = new_plant_record(
            self._table, work_array(self._table), self._stages, self._q, self._v, self._period
        )

    def _make_table(self) -> FloatArray:
        return plant_table(
            self._model, self.armature, self.viscous, self.coulomb, self.coulomb_smoothing,
            self._limits,
        )  # fmt: skip

    def _check_against_pinocchio(self) -> None:
        """The compiled ABA against ``pinocchio.aba`` (friction removed) at three seeded states."""
        rng = np.random.default_rng(0)
        data = self._model.createData()
        work, out = work_array(self._table), np.zeros(self.nv)
        for _ in range(3):
            q = self.robot.random_configuration(rng)
            v, tau = rng.standard_normal((2, self.nv))
            forward_dynamics(self._table, work, q, v, tau, out)
            friction = friction_torque(
                v, viscous=self.viscous, coulomb=self.coulomb, smoothing=self.coulomb_smoothing
            )
            reference = np.asarray(pin.aba(self._model, data, q, v, tau - friction))
            error = float(np.max(np.abs(out - reference))) / max(
                1.0, float(np.max(np.abs(reference)))
            )
            if not error <= SELF_CHECK_TOLERANCE:
                raise UnsupportedRobotError(
                    f"fracpin's compiled dynamics differ from pinocchio.aba by {error:.3g}"
                    f" (relative) on robot {self.name!r}: use fp.plants.PinocchioPlant",
                    name="robot", value=self.name, expected="agreement to 1e-9",
                )  # fmt: skip

    @property
    def torque_limits(self) -> FloatArray | None:
        """Saturation [N·m] of each joint, or ``None``."""
        return None if self._limits is None else self._limits.copy()

    @torque_limits.setter
    def torque_limits(self, limits: ArrayLike | None) -> None:
        self._limits = torque_limit_vector(limits, self.robot.effort_limits)
        self._table[...] = self._make_table()

    @property
    def q(self) -> FloatArray:
        """Configuration now, shape ``(nq,)`` [rad or m] (a copy)."""
        return self._q.copy()

    @property
    def v(self) -> FloatArray:
        """Joint velocity now, shape ``(nv,)`` [rad/s or m/s] (a copy)."""
        return self._v.copy()

    def reset(self, q: ArrayLike, v: ArrayLike) -> None:
        """Put the plant in the state ``(q, v)`` [rad, rad/s] (copied)."""
        self._q[:] = as_vector(q, self.nq, "q")
        self._v[:] = as_vector(v, self.nv, "v")

    def compiled_step(self, dt: float, steps: int = 1) -> Record:
        """The :data:`PlantRecord`, set for control periods of ``dt`` [s] (the compiled loop's).

        Raises:
            ParameterError: ``dt`` is not a whole number of ``timestep``, or a step too long
                for the friction (:func:`~fracpin.simulation.plant.check_friction_step`).
        """
        n = substep_count(dt, self.timestep)
        if dt / n != self._checked:
            mass = self.robot.mass_matrix(self._q) + np.diag(self.armature - self.robot.armature)
            check_friction_step(
                mass, self.viscous, dt / n, self.name, list(self.robot.joint_names)
            )  # fmt: skip
            self._checked = dt / n
        self._period[:] = dt / n, n
        return self.record

    def step(self, tau: ArrayLike, duration: float) -> FloatArray:
        """Hold the torque ``tau`` [N·m] for ``duration`` [s]; return the torque applied.

        Raises:
            DimensionError: ``tau`` is not of shape ``(nv,)``.
            NonFiniteError: ``tau`` is not finite.
        """
        record = self.compiled_step(duration)
        if not (is_kernel_vector(tau) and plant_step(record, tau)):  # type: ignore[arg-type]
            tau = np.ascontiguousarray(as_vector(tau, self.nv, "tau"))
            plant_step(record, tau)
        if self._limits is None:
            return tau  # type: ignore[return-value]  # as the other plants: the torque itself
        return self._stages[1, : self.nv].copy()

    def friction_torque(self, v: ArrayLike) -> FloatArray:
        r"""Joint friction :math:`F_v v + F_c \operatorname{sgn}_\varepsilon(v)` [N·m] at ``v``."""
        return friction_torque(
            v, viscous=self.viscous, coulomb=self.coulomb, smoothing=self.coulomb_smoothing
        )

    def describe(self) -> dict[str, Any]:
        """The plant's settings, JSON-able (recorded in a run's metadata)."""
        limits = self.torque_limits
        return {
            "kind": "compiled",
            "robot": self.name,
            "integrator": "rk4",
            "timestep": self.timestep,
            "torque_limits": None if limits is None else limits.tolist(),
            "viscous": self.viscous.tolist(),
            "coulomb": self.coulomb.tolist(),
            "coulomb_smoothing": self.coulomb_smoothing,
            "armature": self.armature.tolist(),
            "engine": "compiled",
        }

    def __repr__(self) -> str:
        limits = self.torque_limits
        return (
            f"CompiledPlant({self.name!r}, viscous={self.viscous.tolist()},"
            f" coulomb={self.coulomb.tolist()}, armature={self.armature.tolist()},"
            f" torque_limits={None if limits is None else limits.tolist()})"
        )


__all__ = ["SELF_CHECK_TOLERANCE", "CompiledPlant", "PlantRecord", "new_plant_record", "plant_step"]
