"""Joint limits in angle coordinates, from a robot's URDF or given values.

:class:`JointLimits` holds per-degree-of-freedom position, velocity and
acceleration bounds (``nv`` entries each, ``inf`` where there is none);
:func:`angle_limits` reads a robot's position limits in angle (tangent)
coordinates. :func:`fracpin.trajectories.check_limits` checks a trajectory
against them.

Example:
    >>> limits = JointLimits.from_robot(robot, acceleration=10.0, scale=0.9)
    >>> limits.missing          # what the URDF lacked, e.g. ["velocity: joint_3"]
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import DimensionError
from ..types import FloatArray
from ..validation import positive_scalar
from .robot import Robot

__all__ = ["JointLimits", "angle_limits"]


@dataclass(frozen=True)
class JointLimits:
    """Per-joint bounds in angle coordinates (``nv`` entries each, ``inf`` = none).

    Attributes:
        lower: Lower position limits [rad].
        upper: Upper position limits [rad].
        velocity: Velocity limits [rad/s] (symmetric).
        acceleration: Acceleration limits [rad/s²] (symmetric).
        names: Joint names, for messages (default ``#0``, ``#1``...).
        missing: Which limits the URDF lacked and were taken from the given
            defaults, e.g. ``["velocity: joint_3"]``.
    """

    lower: FloatArray
    upper: FloatArray
    velocity: FloatArray
    acceleration: FloatArray
    names: list[str] = field(default_factory=list)
    missing: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        arrays = {
            key: np.atleast_1d(np.asarray(getattr(self, key), dtype=float))
            for key in ("lower", "upper", "velocity", "acceleration")
        }
        n = max(a.size for a in arrays.values())
        for key, array in arrays.items():
            if array.size == 1:
                array = np.full(n, float(array[0]))
            if array.shape != (n,) or np.any(np.isnan(array)):
                raise DimensionError(
                    f"{key} limits must be a scalar or ({n},) without NaN, got {array}",
                    name=key,
                    expected=(n,),
                    got=array.shape,
                )
            object.__setattr__(self, key, array)

    @classmethod
    def from_robot(
        cls,
        robot: Robot,
        *,
        acceleration: ArrayLike = np.inf,
        velocity: ArrayLike = np.inf,
        lower: ArrayLike = -np.inf,
        upper: ArrayLike = np.inf,
        scale: float = 1.0,
    ) -> JointLimits:
        """Limits of ``robot``'s URDF, with given values where the URDF has none.

        Args:
            robot: The robot.
            acceleration: Acceleration limits [rad/s²] (URDFs carry none), scalar or ``(nv,)``.
            velocity: Velocity limits used where the URDF has none.
            lower: Lower position limits used where the URDF has none.
            upper: Upper position limits used where the URDF has none.
            scale: Factor in (0, 1] applied to the URDF's limits (a safety margin;
                position limits shrink about their middle).

        Returns:
            The limits; :attr:`missing` lists what came from the defaults.
        """
        nv = int(robot.nv)
        names = list(robot.joint_names)
        scale = positive_scalar(scale, "scale")
        urdf_lower, urdf_upper = angle_limits(robot)
        urdf_vel = np.asarray(robot.velocity_limits, dtype=float).copy()
        urdf_vel[urdf_vel <= 0.0] = np.inf  # URDF velocity 0 means "not given"
        urdf_vel = urdf_vel * scale
        bounded = np.isfinite(urdf_lower) & np.isfinite(urdf_upper)
        with np.errstate(invalid="ignore"):
            middle = np.where(bounded, 0.5 * (urdf_lower + urdf_upper), 0.0)
        urdf_lower = middle + scale * (urdf_lower - middle)
        urdf_upper = middle + scale * (urdf_upper - middle)
        dof_names = _dof_names(robot)
        continuous = _continuous_dofs(robot)
        missing: list[str] = []

        def fill(urdf: FloatArray, given: ArrayLike, label: str, position: bool) -> FloatArray:
            given_arr = np.broadcast_to(np.asarray(given, dtype=float), (nv,))
            gap = ~np.isfinite(urdf)
            # continuous joints have no position limit by design: not "missing"
            reported = gap & np.isfinite(given_arr) & ~(continuous if position else False)
            if np.any(reported):
                joints = [dof_names[i] for i in np.flatnonzero(reported)]
                missing.append(f"{label}: " + ", ".join(joints))
            return np.where(gap, given_arr, urdf)

        return cls(
            lower=fill(urdf_lower, lower, "lower position", True),
            upper=fill(urdf_upper, upper, "upper position", True),
            velocity=fill(urdf_vel, velocity, "velocity", False),
            acceleration=np.broadcast_to(np.asarray(acceleration, float), (nv,)).copy(),
            names=dof_names if len(dof_names) == nv else names,
            missing=missing,
        )


def _dof_names(robot: Robot) -> list[str]:
    """One name per degree of freedom (joint names repeated for multi-dof joints)."""
    model = robot.model
    names: list[str] = []
    for j in range(1, model.njoints):
        names += [model.names[j]] * int(model.joints[j].nv)
    return names


def _continuous_dofs(robot: Robot) -> NDArray[np.bool_]:
    """Mask of the degrees of freedom of continuous joints (``nq > nv``)."""
    model = robot.model
    mask = np.zeros(int(robot.nv), dtype=bool)
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.nq != joint.nv:
            mask[joint.idx_v : joint.idx_v + joint.nv] = True
    return mask


def angle_limits(robot: Robot) -> tuple[FloatArray, FloatArray]:
    """Position limits in angle (tangent) coordinates, ``(nv,)`` each.

    Joints with as many configuration as velocity coordinates keep their
    URDF limits; continuous joints (``nq > nv``) get ``-inf``/``inf``.
    """
    model = robot.model
    lower = np.full(int(robot.nv), -np.inf)
    upper = np.full(int(robot.nv), np.inf)
    lo_q = np.asarray(robot.lower_limits, dtype=float)
    hi_q = np.asarray(robot.upper_limits, dtype=float)
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.nq == joint.nv:
            iq, iv, k = joint.idx_q, joint.idx_v, joint.nv
            lower[iv : iv + k] = lo_q[iq : iq + k]
            upper[iv : iv + k] = hi_q[iq : iq + k]
    # URDFs without limits give huge sentinel values in Pinocchio
    lower[lower <= -1e10] = -np.inf
    upper[upper >= 1e10] = np.inf
    return lower, upper
