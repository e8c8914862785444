"""The trajectory protocol, and what works on any trajectory.

A trajectory is any callable ``traj(t) -> (q_d, v_d, a_d)`` (:class:`Trajectory`).
This module holds the base of the analytic trajectories
(:class:`JointTrajectory`: vectorised evaluation), the wrapper that maps joint
angles to configurations (:class:`ManifoldTrajectory`), batch evaluation of
any callable (:func:`sample`) and the limit check (:func:`check_limits`).
The concrete trajectories (:class:`~fracpin.trajectories.Cosine`,
:class:`~fracpin.trajectories.FourierSeries`) are in
:mod:`fracpin.trajectories`, which re-exports every name here.

Example:
    >>> Q, V, A = sample(traj, np.linspace(0.0, 1.0, 11))   # (11, n) each
    >>> check_limits(traj, JointLimits.from_robot(robot, acceleration=10.0))
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import DimensionError, NonFiniteError, ParameterError, TrajectoryError
from ..robots.limits import JointLimits
from ..robots.robot import Robot
from ..types import FloatArray, Trajectory, Triple
from ..validation import positive_scalar

__all__ = [
    "JointTrajectory",
    "ManifoldTrajectory",
    "Trajectory",
    "as_floats",
    "check_limits",
    "sample",
]


class JointTrajectory:
    """Base of the analytic trajectories: vectorised evaluation and limit checks.

    Subclasses implement :meth:`evaluate` on a 1-D array of times and set
    :attr:`n` (number of joints) and :attr:`period` [s] (``inf`` if aperiodic).
    """

    n: int
    period: float

    def evaluate(self, t: FloatArray) -> Triple:
        """Return ``(Q, V, A)``, each ``(N, n)``, at the ``N`` times ``t`` [s]."""
        raise NotImplementedError

    def __call__(self, t: ArrayLike) -> Triple:
        """Evaluate at a scalar time (``(n,)`` arrays) or an array of times (``(N, n)``)."""
        times = as_floats(t, "t")
        if times.ndim > 1:
            raise DimensionError(
                f"t must be a scalar or a 1-D array, got shape {times.shape}",
                name="t",
                expected="scalar or (N,)",
                got=times.shape,
            )
        if not np.all(np.isfinite(times)):
            raise NonFiniteError("t must be finite", name="t", index=())
        q, v, a = self.evaluate(np.atleast_1d(times))
        if times.ndim == 0:
            return q[0], v[0], a[0]
        return q, v, a

    def check_limits(
        self,
        limits: JointLimits | Robot,
        duration: float | None = None,
        samples: int = 2001,
    ) -> None:
        """Raise :class:`TrajectoryError` if the trajectory leaves ``limits``.

        See :func:`check_limits`.
        """
        check_limits(self, limits, duration=duration, samples=samples)


def as_floats(value: Any, name: str) -> FloatArray:
    """``value`` as a float array, or a :class:`ParameterError` naming it.

    Args:
        value: Numbers (scalar or array-like).
        name: The argument's name, for the error.

    Returns:
        ``value`` as a float array.

    Raises:
        ParameterError: ``value`` is not numeric.
    """
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ParameterError(
            f"{name} must be numeric, got {value!r}", name=name, value=value, expected="numbers"
        ) from exc


class ManifoldTrajectory:
    """Joint angles mapped to configurations, for robots with continuous joints.

    Returns ``q_d = robot.integrate(robot.neutral(), angles)`` (shape ``(nq,)``)
    with the velocity and acceleration of the wrapped trajectory (shape ``(nv,)``).

    Args:
        trajectory: A trajectory of ``nv`` joint angles.
        robot: The robot whose configuration space is used.
    """

    def __init__(self, trajectory: Callable[[float], Triple], robot: Robot) -> None:
        self.trajectory = trajectory
        self.robot = robot
        self._neutral = np.asarray(robot.neutral(), dtype=float)
        self.n = int(robot.nv)
        self.period = float(getattr(trajectory, "period", float("inf")))
        # Fast path: every joint is 1-to-1 (q = neutral + angle) or a continuous
        # revolute joint stored as (cos, sin); otherwise fall back to integrate.
        self._linear: list[tuple[int, int, int]] = []
        self._circle: list[tuple[int, int]] = []
        self._fast = True
        model = robot.model
        for j in range(1, model.njoints):
            joint = model.joints[j]
            if joint.nq == joint.nv:
                self._linear.append((joint.idx_q, joint.idx_v, joint.nv))
            elif joint.nq == 2 and joint.nv == 1 and "RUB" in joint.shortname():
                self._circle.append((joint.idx_q, joint.idx_v))
            else:
                self._fast = False

    def configurations(self, angles: FloatArray) -> FloatArray:
        """Map ``(N, nv)`` angles (from the neutral configuration) to ``(N, nq)`` configurations."""
        angles = np.atleast_2d(angles)
        if not self._fast:
            return np.array([self.robot.integrate(self._neutral, row) for row in angles])
        q = np.tile(self._neutral, (angles.shape[0], 1))
        for iq, iv, k in self._linear:
            q[:, iq : iq + k] += angles[:, iv : iv + k]
        for iq, iv in self._circle:
            c0, s0 = self._neutral[iq], self._neutral[iq + 1]
            c, s = np.cos(angles[:, iv]), np.sin(angles[:, iv])
            q[:, iq], q[:, iq + 1] = c0 * c - s0 * s, s0 * c + c0 * s
        return q

    def __call__(self, t: ArrayLike) -> Triple:
        """Evaluate at a scalar time or an array of times (rows are samples)."""
        theta, v, a = self.trajectory(t)  # type: ignore[arg-type]
        theta = np.asarray(theta, dtype=float)
        q = self.configurations(theta)
        return (q[0] if theta.ndim == 1 else q), v, a

    def check_limits(
        self, limits: JointLimits | Robot, duration: float | None = None, samples: int = 2001
    ) -> None:
        """Check the wrapped angles against ``limits`` (see :func:`check_limits`)."""
        check_limits(self.trajectory, limits, duration=duration, samples=samples)


def sample(trajectory: Callable[..., Any], times: ArrayLike) -> Triple:
    """Evaluate any trajectory at ``N`` times; returns ``(Q, V, A)`` with ``N`` rows.

    Uses the vectorised form of :class:`JointTrajectory` and
    :class:`ManifoldTrajectory`, and a loop (checking shapes and finiteness)
    for any other callable.

    Raises:
        TrajectoryError: The callable returned arrays of unequal length or non-finite values.
    """
    t = np.atleast_1d(np.asarray(times, dtype=float))
    if isinstance(trajectory, JointTrajectory | ManifoldTrajectory):
        q, v, a = trajectory(t)
    else:
        rows = [trajectory(float(ti)) for ti in t]
        try:
            q, v, a = (np.array([np.asarray(r[k], dtype=float) for r in rows]) for k in range(3))
        except (ValueError, TypeError, IndexError) as exc:
            raise TrajectoryError(
                "a trajectory must return (q_d, v_d, a_d) of fixed shapes", problem=str(exc)
            ) from exc
    for name, arr in (("q_d", q), ("v_d", v), ("a_d", a)):
        if arr.ndim != 2 or not np.all(np.isfinite(arr)):
            bad = np.argwhere(~np.isfinite(arr)) if arr.ndim == 2 else None
            time = float(t[bad[0][0]]) if bad is not None and bad.size else None
            raise TrajectoryError(
                f"trajectory returned a bad {name} (shape {arr.shape}, non-finite at t = {time})",
                name=name,
                time=time,
            )
    return q, v, a


def check_limits(
    trajectory: Callable[..., Any],
    limits: JointLimits | Robot,
    duration: float | None = None,
    samples: int = 2001,
) -> None:
    """Raise :class:`TrajectoryError` at the first sample outside the limits.

    Args:
        trajectory: A trajectory returning joint angles (``nv`` columns).
        limits: :class:`JointLimits`, or a robot (its URDF limits, no acceleration limit).
        duration: Time span checked [s]; default one period (or 10 s if aperiodic).
        samples: Number of equally spaced samples over ``[0, duration]``.

    Raises:
        TrajectoryError: With attributes ``joint``, ``time`` [s], ``limit``
            (``"lower position"``, ``"upper position"``, ``"velocity"`` or
            ``"acceleration"``), ``value`` and ``bound``.
    """
    if not isinstance(limits, JointLimits):
        limits = JointLimits.from_robot(limits)
    if duration is None:
        period = float(getattr(trajectory, "period", np.inf))
        duration = period if np.isfinite(period) else 10.0
    duration = positive_scalar(duration, "duration")
    t = np.linspace(0.0, duration, int(samples))
    q, v, a = sample(trajectory, t)
    if q.shape[1] != limits.lower.size:
        raise DimensionError(
            f"trajectory has {q.shape[1]} joints, limits have {limits.lower.size}",
            name="trajectory",
            expected=limits.lower.size,
            got=q.shape[1],
        )
    tol = 1e-9
    checks = (
        ("lower position", -q, -limits.lower, "q"),
        ("upper position", q, limits.upper, "q"),
        ("velocity", np.abs(v), limits.velocity, "|v|"),
        ("acceleration", np.abs(a), limits.acceleration, "|a|"),
    )
    first: tuple[int, int, str, float, float, str] | None = None
    for label, value, bound, symbol in checks:
        over = value > bound + tol * np.maximum(1.0, np.abs(bound))
        if np.any(over):
            k, j = np.argwhere(over)[0]
            if first is None or k < first[0]:
                sign = -1.0 if label == "lower position" else 1.0
                first = (
                    int(k),
                    int(j),
                    label,
                    sign * float(value[k, j]),
                    sign * float(bound[j]),
                    symbol,
                )
    if first is not None:
        k, j, label, got, limit, symbol = first
        name = limits.names[j] if j < len(limits.names) else f"#{j}"
        raise TrajectoryError(
            f"joint {name!r} violates its {label} limit at t = {t[k]:.4g} s: "
            f"{symbol} = {got:.6g}, limit {limit:.6g}",
            joint=name,
            time=float(t[k]),
            limit=label,
            value=got,
            bound=limit,
        )
