"""Tests of fracpin.simulation.dynamics_kernel: the compiled ABA and RK4 equal Pinocchio's."""

from __future__ import annotations

import functools

import numpy as np
import pinocchio as pin
import pytest

import fracpin as fp
from fracpin.simulation.dynamics_kernel import (
    forward_dynamics,
    plant_table,
    rk4_steps,
    work_arrays,
)
from fracpin.simulation.plant import make_rk4_step

ROBOTS = ["planar_2link", "planar_2link_vertical", "rrp_3dof", "ur5", "panda", "kinova", "skew"]

#: A revolute, a prismatic and a continuous joint about axes that are not x, y or z.
SKEW_URDF = """<robot name="skew">
  <link name="base"/>
  <link name="a"><inertial><origin xyz="0.1 0.05 0.2" rpy="0.3 0.1 0.2"/><mass value="1.7"/>
    <inertia ixx="0.12" ixy="0.01" ixz="0.02" iyy="0.15" iyz="0.01" izz="0.2"/></inertial></link>
  <link name="b"><inertial><origin xyz="0.02 0.1 0.1" rpy="0.1 0.2 0.3"/><mass value="1.1"/>
    <inertia ixx="0.04" ixy="0.002" ixz="0.001" iyy="0.05" iyz="0.003" izz="0.06"/>
  </inertial></link>
  <link name="c"><inertial><origin xyz="0.05 0.02 0.1" rpy="0.4 0 0.1"/><mass value="0.6"/>
    <inertia ixx="0.02" ixy="0.001" ixz="0.0" iyy="0.03" iyz="0.002" izz="0.02"/>
  </inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/>
    <origin xyz="0 0.1 0.2" rpy="0.2 0.1 0"/><axis xyz="0.8 0 0.6"/>
    <limit lower="-3" upper="3" effort="10" velocity="5"/></joint>
  <joint name="j2" type="prismatic"><parent link="a"/><child link="b"/>
    <origin xyz="0.1 0.2 0.1" rpy="0.1 0.3 0"/><axis xyz="0 0.8 0.6"/>
    <limit lower="-0.5" upper="0.5" effort="10" velocity="1"/></joint>
  <joint name="j3" type="continuous"><parent link="b"/><child link="c"/>
    <origin xyz="0.2 0.1 0" rpy="0.3 0.2 0.1"/><axis xyz="0.64 0.6 0.48"/>
    <limit effort="10" velocity="5"/></joint>
</robot>"""


def _robot(name: str) -> fp.Robot:
    return fp.Robot.from_urdf(SKEW_URDF) if name == "skew" else fp.load_robot(name)


def _relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


def _setup(robot: fp.Robot, smoothing: float = 0.01, seed: int = 0):  # type: ignore[no-untyped-def]
    """A model with random armature and friction, its table and Pinocchio's forward dynamics."""
    rng = np.random.default_rng(seed)
    armature, viscous, coulomb = rng.uniform(0.0, 0.2, (3, robot.nv))
    model = robot.model.copy()
    model.armature = armature
    data = model.createData()
    sign = (lambda v: np.tanh(v / smoothing)) if smoothing else np.sign

    def forward(q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        return pin.aba(model, data, q, v, tau - (viscous * v + coulomb * sign(v)))

    table = plant_table(model, armature, viscous, coulomb, smoothing)
    return table, forward, rng


@pytest.mark.parametrize("name", ROBOTS)
def test_forward_dynamics_equals_pinocchio_aba_with_armature_and_friction(name: str) -> None:
    """The compiled ABA gives pin.aba (model.armature set, tau minus friction) to 1e-12."""
    robot = _robot(name)
    table, reference, rng = _setup(robot)
    work, _ = work_arrays(table, robot.nq)
    out = np.empty(robot.nv)
    worst = 0.0
    for _ in range(30):
        q = robot.random_configuration(rng)
        v, tau = 2.0 * rng.standard_normal((2, robot.nv))
        forward_dynamics(table, work, q, v, tau, out)
        worst = max(worst, _relative(out, reference(q, v, tau)))
    assert worst < 1e-12


def test_forward_dynamics_equals_mass_matrix_solve() -> None:
    """Gravity included: (M + diag(I_a)) a + C v + g = tau on the vertical arm."""
    robot = fp.load_robot("planar_2link_vertical")
    armature = np.array([0.03, 0.07])
    z = np.zeros(2)
    table = plant_table(robot.model, armature, z, z, 0.0)
    work, _ = work_arrays(table, robot.nq)
    rng = np.random.default_rng(1)
    out = np.empty(2)
    for _ in range(10):
        q, v, tau = rng.standard_normal((3, 2))
        forward_dynamics(table, work, q, v, tau, out)
        mass = robot.mass_matrix(q) + np.diag(armature)
        expected = np.linalg.solve(mass, tau - robot.inverse_dynamics(q, v, z))
        np.testing.assert_allclose(out, expected, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize(("name", "smoothing"), [("ur5", 0.01), ("kinova", 0.01), ("skew", 0.0)])
def test_rk4_steps_equal_make_rk4_step(name: str, smoothing: float) -> None:
    """Five compiled RK4 steps equal five make_rk4_step steps (vector space or manifold)."""
    robot = _robot(name)
    table, reference, rng = _setup(robot, smoothing, seed=2)
    work, stages = work_arrays(table, robot.nq)
    integrate = None if robot.nq == robot.nv else functools.partial(pin.integrate, robot.model)
    h = 2e-4
    step = make_rk4_step(reference, integrate, robot.nv, h)
    for _ in range(5):
        q0 = robot.random_configuration(rng)
        v0, tau = rng.standard_normal((2, robot.nv))
        q, v = q0.copy(), v0.copy()
        assert rk4_steps(table, work, stages, q, v, tau, h, 5)
        expected_q, expected_v = q0, v0
        for _ in range(5):
            expected_q, expected_v = step(expected_q, expected_v, tau)
        assert _relative(q, expected_q) < 1e-13
        assert _relative(v, expected_v) < 1e-12


def test_rk4_steps_refuse_a_bad_torque_without_moving() -> None:
    """A torque of the wrong size or with NaN/inf returns False and leaves the state alone."""
    robot = fp.load_robot("planar_2link")
    table, _, _ = _setup(robot)
    work, stages = work_arrays(table, robot.nq)
    q, v = np.array([0.1, 0.2]), np.array([0.3, 0.4])
    for tau in (np.array([1.0, np.nan]), np.array([np.inf, 0.0]), np.ones(3)):
        assert not rk4_steps(table, work, stages, q, v, tau, 1e-3, 2)
        np.testing.assert_array_equal(np.concatenate([q, v]), [0.1, 0.2, 0.3, 0.4])


def test_huge_torque_gives_non_finite_state_without_error() -> None:
    """Overflowing accelerations give inf/NaN states (numpy error model), not an exception."""
    robot = fp.load_robot("planar_2link")
    table, _, _ = _setup(robot)
    work, stages = work_arrays(table, robot.nq)
    q, v = np.zeros(2), np.zeros(2)
    assert rk4_steps(table, work, stages, q, v, np.array([1e308, -1e308]), 1e-3, 50)
    assert not np.all(np.isfinite(v))


def test_a_spherical_joint_is_named() -> None:
    """A joint the compiled engine cannot simulate raises ParameterError naming it."""
    model = pin.Model()
    hinge = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "hinge")
    model.appendBodyToJoint(hinge, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3.Identity())
    ball = model.addJoint(hinge, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
    model.appendBodyToJoint(ball, pin.Inertia.FromSphere(1.0, 0.1), pin.SE3.Identity())
    z = np.zeros(model.nv)
    with pytest.raises(fp.ParameterError, match="'ball'") as info:
        plant_table(model, z, z, z, 0.01)
    assert info.value.name == "engine"
    with pytest.raises(fp.ParameterError, match="'ball'"):
        fp.plants.PinocchioPlant(fp.Robot(model, name="ball"), engine="compiled")
