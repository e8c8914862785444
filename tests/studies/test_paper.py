"""Tests for fracpin.studies.paper: Table 1, theta*, gains and the 4-parameter regressor."""

from __future__ import annotations

import dataclasses
import functools

import numpy as np
import pytest

import fracpin as fp
from fracpin.errors import DimensionError, UnsupportedRobotError
from fracpin.studies import paper


@functools.cache
def arm():
    robot = fp.load_robot("planar_2link")
    return robot, fp.Regressor(robot), paper.paper_parametrization(robot)


def test_theta_star_matches_the_paper():
    """θ* = [3.34, 0.97, 1.03923, 0.6] (the paper prints 1.0392)."""
    np.testing.assert_allclose(paper.THETA_STAR, [3.34, 0.97, 1.03923, 0.6], atol=5e-6)
    np.testing.assert_allclose(paper.THETA_STAR[2], 1.2 * np.cos(np.pi / 6), rtol=1e-15)


def test_theta_star_is_computed_from_table_1():
    """Changing a Table 1 value changes θ (θ* is not typed in)."""
    heavier = dataclasses.replace(paper.TABLE_1, me=3.0)
    assert heavier.theta()[1] == pytest.approx(0.25 + 3.0 * 0.36)
    np.testing.assert_array_equal(paper.TABLE_1.theta(), paper.THETA_STAR)


def test_gains_of_section_4():
    """Λ, K_D, Γ, λ_f and θ(0) have the paper's values."""
    np.testing.assert_array_equal(paper.LAMBDA, np.diag([20.0, 20.0]))
    np.testing.assert_array_equal(paper.KD, np.diag([300.0, 300.0]))
    np.testing.assert_array_equal(np.diag(paper.GAMMA), [3.423525, 0.86080156, 0.83288, 0.24402])
    assert paper.LAM_F == 120.0
    np.testing.assert_array_equal(paper.THETA0, np.zeros(4))


def test_urdf_parameters_map_to_theta_star():
    """planar_2link.urdf's standard parameters map to θ* exactly."""
    robot, _, par = arm()
    np.testing.assert_allclose(par.from_standard(robot.parameters), paper.THETA_STAR, rtol=1e-14)


def test_paper_regressor_times_theta_star_is_pinocchio_dynamics():
    """paper_regressor @ θ* == M ar + C vr from Pinocchio on planar_2link, to 1e-9."""
    robot, _, _ = arm()
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(50):
        q = robot.random_configuration(rng)
        v, vr, ar = rng.standard_normal((3, 2))
        expected = robot.mass_matrix(q) @ ar + robot.coriolis_matrix(q, v) @ vr
        got = paper.paper_regressor(q, v, vr, ar) @ paper.THETA_STAR
        worst = max(worst, float(np.max(np.abs(got - expected)) / np.max(np.abs(expected))))
    assert worst < 1e-9


def test_paper_mass_matrix_form():
    """M11 = θ1 + 2θ3 cos q2 + 2θ4 sin q2, M12 = θ2 + θ3 cos q2 + θ4 sin q2, M22 = θ2."""
    robot, _, _ = arm()
    t1, t2, t3, t4 = paper.THETA_STAR
    for q2 in np.linspace(-3, 3, 7):
        M = robot.mass_matrix([0.2, q2])
        c, s = np.cos(q2), np.sin(q2)
        np.testing.assert_allclose(
            M,
            [[t1 + 2 * t3 * c + 2 * t4 * s, t2 + t3 * c + t4 * s], [t2 + t3 * c + t4 * s, t2]],
            rtol=1e-12,
        )


def test_projected_slotine_li_is_the_paper_regressor():
    """project(slotine_li) == paper_regressor: the 4x4 map is exact on every state."""
    robot, reg, par = arm()
    rng = np.random.default_rng(1)
    for _ in range(50):
        q = robot.random_configuration(rng)
        v, vr, ar = rng.standard_normal((3, 2))
        np.testing.assert_allclose(
            par.project(reg.slotine_li(q, v, vr, ar)),
            paper.paper_regressor(q, v, vr, ar),
            atol=1e-12,
        )


def test_map_from_base_parameters_is_invertible():
    """θ = T θ_base with T an invertible 4x4 matrix."""
    _, _, par = arm()
    assert par.to_base.shape == (4, 4)
    assert np.linalg.cond(par.to_base) < 1e3
    theta_base = par.base.from_standard(arm()[0].parameters)
    np.testing.assert_allclose(par.to_base @ theta_base, paper.THETA_STAR, rtol=1e-13)
    np.testing.assert_allclose(
        np.linalg.solve(par.to_base, paper.THETA_STAR), theta_base, rtol=1e-13
    )


def test_paper_parametrization_names():
    """The paper's parametrization has 4 parameters named theta1..theta4."""
    assert arm()[2].dim == 4
    assert arm()[2].names == ["theta1", "theta2", "theta3", "theta4"]


def test_paper_parametrization_needs_a_two_link_arm():
    """Another robot gives UnsupportedRobotError."""
    with pytest.raises(UnsupportedRobotError, match="2-link"):
        paper.paper_parametrization(fp.load_robot("rrp_3dof"))


def test_paper_regressor_checks_its_inputs():
    """A wrong-length argument gives DimensionError naming it."""
    with pytest.raises(DimensionError, match="vr"):
        paper.paper_regressor(np.zeros(2), np.zeros(2), np.zeros(3), np.zeros(2))


def test_trajectory_constants_are_declared():
    """Eq. (29)'s constants exist (amplitudes per joint, frequency) and start at rest at 0."""
    assert paper.TRAJECTORY_AMPLITUDE.shape == (2,)
    assert paper.TRAJECTORY_FREQUENCY > 0
    np.testing.assert_array_equal(paper.Q0, np.zeros(2))


def test_eq29_trajectory_by_value():
    """Eq. (29): q_d1 = π/6 − (π/6) cos 2πt, q_d2 = π/4 − (π/4) cos 2πt, with its derivatives."""
    trajectory = paper.trajectory()
    for t in (0.0, 0.1, 0.25, 0.5, 0.8, 1.3, 7.77):
        q, v, a = trajectory(t)
        w = 2.0 * np.pi
        amplitude = np.array([np.pi / 6.0, np.pi / 4.0])
        np.testing.assert_allclose(q, amplitude - amplitude * np.cos(w * t), atol=1e-15)
        np.testing.assert_allclose(v, amplitude * w * np.sin(w * t), atol=1e-13)
        np.testing.assert_allclose(a, amplitude * w**2 * np.cos(w * t), atol=1e-12)
    np.testing.assert_allclose(trajectory(0.5)[0], [np.pi / 3.0, np.pi / 2.0], atol=1e-15)
