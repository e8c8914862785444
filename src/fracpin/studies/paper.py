r"""The paper's case study (Section 4) in one place.

The 2-link arm of Table 1 moves in the horizontal plane (``g(q) = 0``). Its
dynamics are linear in four parameters,

.. math::
    \theta_1 = I_1 + m_1 l_{c1}^2 + I_e + m_e l_{ce}^2 + m_e l_1^2,\quad
    \theta_2 = I_e + m_e l_{ce}^2,\quad
    \theta_3 = m_e l_1 l_{ce}\cos\delta_e,\quad
    \theta_4 = m_e l_1 l_{ce}\sin\delta_e,

with :math:`M_{11} = \theta_1 + 2\theta_3\cos q_2 + 2\theta_4\sin q_2`,
:math:`M_{12} = \theta_2 + \theta_3\cos q_2 + \theta_4\sin q_2`,
:math:`M_{22} = \theta_2`, and :math:`h = \theta_3\sin q_2 - \theta_4\cos q_2`,
:math:`C = [[-h\dot q_2, -h(\dot q_1+\dot q_2)], [h\dot q_1, 0]]`.
``urdf/planar_2link.urdf`` is this arm (link 2's centre of mass at
``(l_ce cos δe, -l_ce sin δe, 0)``), so its base parameters map to
:data:`THETA_STAR` (:func:`paper_parametrization`).

Example:
    >>> from fracpin import paper, load_robot
    >>> robot = load_robot("planar_2link")
    >>> par = paper.paper_parametrization(robot)
    >>> par.from_standard(robot.parameters)   # == paper.THETA_STAR
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..errors import UnsupportedRobotError
from ..regressors.parametrization import BaseParameters, LinearParametrization
from ..robots.robot import Robot
from ..trajectories.cosine import Cosine
from ..types import FloatArray
from ..validation import as_vector


@dataclass(frozen=True)
class ArmParameters:
    """Physical parameters of the paper's 2-link arm (Table 1).

    Attributes:
        m1: Mass of link 1 [kg].
        l1: Length of link 1 [m].
        me: Mass of link 2 with its load (the "end-effector") [kg].
        delta_e: Angle of link 2's centre of mass from its axis [rad].
        I1: Inertia of link 1 about its centre of mass [kg m^2].
        lc1: Distance from joint 1 to link 1's centre of mass [m].
        Ie: Inertia of link 2 about its centre of mass [kg m^2].
        lce: Distance from joint 2 to link 2's centre of mass [m].
    """

    m1: float = 1.0
    l1: float = 1.0
    me: float = 2.0
    delta_e: float = math.pi / 6.0
    I1: float = 0.12
    lc1: float = 0.5
    Ie: float = 0.25
    lce: float = 0.6

    def theta(self) -> FloatArray:
        """Return the paper's four parameters ``[θ1, θ2, θ3, θ4]`` [kg m^2]."""
        theta2 = self.Ie + self.me * self.lce**2
        theta1 = self.I1 + self.m1 * self.lc1**2 + theta2 + self.me * self.l1**2
        lever = self.me * self.l1 * self.lce
        return np.array(
            [theta1, theta2, lever * math.cos(self.delta_e), lever * math.sin(self.delta_e)]
        )


TABLE_1 = ArmParameters()
"""Table 1 of the paper."""

THETA_STAR: FloatArray = TABLE_1.theta()
"""True parameters ``[3.34, 0.97, 1.03923, 0.6]`` (the paper prints θ3 = 1.0392)."""

THETA_NAMES = ["theta1", "theta2", "theta3", "theta4"]

LAMBDA: FloatArray = np.diag([20.0, 20.0])
"""Sliding-surface gain Λ [1/s]."""

KD: FloatArray = np.diag([300.0, 300.0])
"""Damping gain K_D [N m s/rad]."""

GAMMA: FloatArray = np.diag([3.423525, 0.86080156, 0.83288, 0.24402])
"""Adaptation gain Γ."""

LAM_F = 120.0
"""Pole λ of the fractional filter λ/(s^α + λ) [1/s^α]."""

THETA0: FloatArray = np.zeros(4)
"""Initial parameter estimate θ(0)."""

Q0: FloatArray = np.zeros(2)
"""Initial configuration [rad] (the arm starts at rest)."""

# Trajectory of eq. (29): q_d1 = π/6 − (π/6) cos 2πt, q_d2 = π/4 − (π/4) cos 2πt [rad]
# (checked against the paper's text; the same motion as Slotine and Li's classic
# example for this arm, Applied Nonlinear Control, Example 9.2).
TRAJECTORY_AMPLITUDE: FloatArray = np.array([math.pi / 6.0, math.pi / 4.0])
"""Amplitudes A_i of eq. (29) [rad]: π/6 and π/4."""

TRAJECTORY_FREQUENCY = 1.0
"""Frequency f of eq. (29) [Hz] (the argument of the cosine is 2πt)."""

TRAJECTORY_FORM = "q_d(t) = A * (1 - cos(2*pi*f*t))"
"""Shape of eq. (29): ``q_d,i(t) = A_i - A_i cos(2π f t)``."""


def trajectory() -> Cosine:
    r"""The desired motion of eq. (29), :math:`q_{d,i} = A_i (1 - \\cos 2\\pi f t)` [rad].

    Returns:
        ``Cosine(TRAJECTORY_AMPLITUDE, TRAJECTORY_FREQUENCY)``, at rest at 0 when ``t = 0``.
    """
    return Cosine(TRAJECTORY_AMPLITUDE, TRAJECTORY_FREQUENCY)


def paper_regressor(q: ArrayLike, v: ArrayLike, vr: ArrayLike, ar: ArrayLike) -> FloatArray:
    r"""Return the paper's ``2 x 4`` Slotine–Li regressor.

    :math:`Y(q, \dot q, \dot q_r, \ddot q_r)\,\theta = M(q)\ddot q_r + C(q,\dot q)\dot q_r`.

    Args:
        q: Joint angles ``(2,)`` [rad].
        v: Joint velocities ``(2,)`` [rad/s].
        vr: Reference velocities ``(2,)`` [rad/s].
        ar: Reference accelerations ``(2,)`` [rad/s^2].
    """
    q = as_vector(q, 2, "q")
    v = as_vector(v, 2, "v")
    vr = as_vector(vr, 2, "vr")
    ar = as_vector(ar, 2, "ar")
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    w = v[1] * vr[0] + (v[0] + v[1]) * vr[1]  # row 1 velocity product
    u = v[0] * vr[0]  # row 2 velocity product
    return np.array(
        [
            [ar[0], ar[1], c2 * (2 * ar[0] + ar[1]) - s2 * w, s2 * (2 * ar[0] + ar[1]) + c2 * w],
            [0.0, ar[0] + ar[1], c2 * ar[0] + s2 * u, s2 * ar[0] - c2 * u],
        ]
    )


def paper_map(robot: Robot) -> FloatArray:
    r"""Return ``G`` ``(4, 20)`` with ``θ = G π`` for a planar 2-link arm.

    With the inertias about the joint origins (Pinocchio's standard
    parameters): :math:`\theta_1 = I_{zz,1} + I_{zz,2} + m_2 l_1^2`,
    :math:`\theta_2 = I_{zz,2}`, :math:`\theta_3 = l_1\,m_2 c_{x,2}`,
    :math:`\theta_4 = -l_1\,m_2 c_{y,2}`; ``l_1`` is read from the model.
    """
    if robot.nv != 2 or robot.nbodies != 2:
        raise UnsupportedRobotError(
            f"the paper's parametrization is for a planar 2-link arm, got {robot.name!r}"
            f" with {robot.nv} joints",
            element=robot.name,
            problem="not a 2-link arm",
        )
    l1 = float(np.linalg.norm(robot.model.jointPlacements[2].translation))
    G = np.zeros((4, 20))
    izz, m, mx, my = 9, 0, 1, 2
    G[0, izz] = G[0, 10 + izz] = 1.0
    G[0, 10 + m] = l1**2
    G[1, 10 + izz] = 1.0
    G[2, 10 + mx] = l1
    G[3, 10 + my] = -l1
    return G


def paper_parametrization(
    robot: Robot, base: BaseParameters | None = None
) -> LinearParametrization:
    """Return the paper's 4-parameter parametrization of a planar 2-link arm.

    It is an invertible linear map of the robot's base parameters
    (``.to_base``), so ``project(Y_std) @ from_standard(pi) == Y_std @ pi``.

    Args:
        robot: A horizontal planar 2-link arm such as ``planar_2link``.
        base: Its base parameters (computed if None).
    """
    return LinearParametrization(robot, paper_map(robot), list(THETA_NAMES), base=base)


__all__ = [
    "GAMMA",
    "KD",
    "LAMBDA",
    "LAM_F",
    "Q0",
    "TABLE_1",
    "THETA0",
    "THETA_NAMES",
    "THETA_STAR",
    "TRAJECTORY_AMPLITUDE",
    "TRAJECTORY_FORM",
    "TRAJECTORY_FREQUENCY",
    "ArmParameters",
    "paper_map",
    "paper_parametrization",
    "paper_regressor",
    "trajectory",
]
