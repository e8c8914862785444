"""Desired joint trajectories: the protocol, the paper's cosine, Fourier excitation.

A trajectory is any callable ``traj(t) -> (q_d, v_d, a_d)``
(:class:`~fracpin.types.Trajectory`). Given a float time ``t`` [s] it returns
three ``(n,)`` arrays: position [rad or m], velocity [rad/s or m/s] and
acceleration [rad/s² or m/s²]. The classes here also take an array of ``N``
times and then return three ``(N, n)`` arrays, for batch regressors.

Coordinates. :class:`Cosine` and :class:`FourierSeries` produce *joint
angles*, one per degree of freedom (``nv`` of them), measured from the
robot's neutral configuration. For robots whose configuration has as many
coordinates as velocities (``nq == nv``) angles and configurations coincide.
For continuous joints Pinocchio stores ``(cos θ, sin θ)`` (``nq > nv``): wrap
the trajectory in :class:`ManifoldTrajectory`, which returns
``q_d = robot.integrate(neutral, angles)`` and keeps ``v_d`` and ``a_d`` in the
tangent space.

Example:
    >>> traj = Cosine(amplitude=[np.pi / 6, np.pi / 4], frequency=1.0)
    >>> Q, V, A = sample(traj, np.linspace(0.0, 1.0, 11))   # (11, 2) each
"""

from ..robots.limits import JointLimits, angle_limits
from ..types import Trajectory
from .cosine import Cosine
from .fourier_series import FourierSeries
from .joint_trajectory import JointTrajectory, ManifoldTrajectory, check_limits, sample

__all__ = [
    "Cosine",
    "FourierSeries",
    "JointLimits",
    "JointTrajectory",
    "ManifoldTrajectory",
    "Trajectory",
    "angle_limits",
    "check_limits",
    "sample",
]
