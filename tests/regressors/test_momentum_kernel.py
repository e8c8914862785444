"""Tests for fracpin.regressors.momentum_kernel: the compiled pass equals Pinocchio's."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import fracpin as fp
from _urdf_samples import SKEW_ARM
from fracpin.regressors.momentum_kernel import describe, momentum_beta_kernel, work_array
from fracpin.robots.chain import chain_robot

ROBOTS = ["planar_2link", "planar_2link_vertical", "rrp_3dof", "panda", "ur5", "kinova"]


def reference(robot: fp.Robot, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Momentum and beta regressors by Pinocchio's per-body calls (the previous path)."""
    return fp.Regressor(robot, compiled=False).momentum_beta(q, v)


def relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


@pytest.mark.parametrize("robot", [*ROBOTS, "chain_32", "skew"])
def test_compiled_pass_equals_pinocchio_per_body_path(robot: str) -> None:
    """Momentum and beta regressors agree with getJointVelocityDerivatives/jointBodyRegressor."""
    if robot == "chain_32":
        model = chain_robot(32)
    elif robot == "skew":
        model = fp.Robot.from_urdf(SKEW_ARM)
    else:
        model = fp.load_robot(robot)
    static = describe(model.model)
    assert static is not None
    out = np.zeros((2, model.nv, 10 * model.nbodies))
    work = work_array(model.nbodies)
    rng = np.random.default_rng(5)
    fast = fp.Regressor(model, compiled=False)
    worst = 0.0
    for _ in range(10):
        q = model.random_configuration(rng)
        v = 2.0 * rng.standard_normal(model.nv)
        momentum_beta_kernel(static, q, v, out, work)
        momentum, beta = fast.momentum_beta(q, v)
        worst = max(worst, relative(out[0], momentum), relative(out[1], beta))
    assert worst < 1e-14


def test_momentum_is_pinocchio_torque_regressor_at_zero_velocity() -> None:
    """The compiled momentum regressor equals computeJointTorqueRegressor(q, 0, v) w/o gravity."""
    robot = fp.Robot.from_urdf(SKEW_ARM)
    model = robot.model.copy()
    model.gravity = pin.Motion.Zero()
    data = model.createData()
    reg = fp.Regressor(robot)
    rng = np.random.default_rng(6)
    for _ in range(10):
        q = robot.random_configuration(rng)
        v = rng.standard_normal(robot.nv)
        expected = pin.computeJointTorqueRegressor(model, data, q, np.zeros(robot.nv), v)
        assert relative(reg.momentum(q, v), expected) < 1e-14


def test_beta_identity_holds_with_the_true_parameters() -> None:
    """Beta regressor times pi is C^T v - g with prismatic, continuous, unaligned joints."""
    robot = fp.Robot.from_urdf(SKEW_ARM)
    reg = fp.Regressor(robot)
    rng = np.random.default_rng(7)
    for _ in range(10):
        q = robot.random_configuration(rng)
        v = rng.standard_normal(robot.nv)
        expected = robot.coriolis_matrix(q, v).T @ v - robot.gravity(q)
        assert relative(reg.beta(q, v) @ robot.parameters, expected) < 1e-12


def test_unsupported_joint_falls_back_to_pinocchio() -> None:
    """A helical joint is not described; the Regressor keeps the per-body path, still exact."""
    model = pin.Model()
    inertia = pin.Inertia(1.2, np.array([0.1, 0.05, 0.2]), np.diag([0.1, 0.2, 0.15]))
    joint = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "a")
    model.appendBodyToJoint(joint, inertia, pin.SE3.Identity())
    ball = model.addJoint(
        joint,
        pin.JointModelHelicalUnaligned(np.array([0.0, 0.6, 0.8]), 0.05),
        pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.4])),
        "b",
    )
    model.appendBodyToJoint(ball, inertia, pin.SE3.Identity())
    assert describe(model) is None
    data = model.createData()
    rng = np.random.default_rng(8)
    robot = fp.Robot(model, name="helical")
    reg = fp.Regressor(robot)
    assert reg._static is None
    pi = np.concatenate([model.inertias[i].toDynamicParameters() for i in (1, 2)])
    for _ in range(5):
        q = rng.uniform(-2.0, 2.0, model.nq)
        v = rng.standard_normal(model.nv)
        C = pin.computeCoriolisMatrix(model, data, q, v)
        g = pin.computeGeneralizedGravity(model, data, q)
        momentum, beta = reg.momentum_beta(q, v)
        assert relative(beta @ pi, C.T @ v - g) < 1e-12
        assert relative(momentum @ pi, pin.crba(model, data, q) @ v) < 1e-12


def test_public_calls_return_copies_trusted_call_its_buffers() -> None:
    """momentum_beta's arrays survive later calls; momentum_beta_trusted reuses its buffers."""
    robot = fp.load_robot("ur5")
    reg = fp.Regressor(robot)
    rng = np.random.default_rng(9)
    q1, q2 = robot.random_configuration(rng), robot.random_configuration(rng)
    v1, v2 = rng.standard_normal((2, robot.nv))
    momentum, beta = reg.momentum_beta(q1, v1)
    kept = momentum.copy(), beta.copy()
    reg.momentum_beta(q2, v2)
    np.testing.assert_array_equal(momentum, kept[0])
    np.testing.assert_array_equal(beta, kept[1])
    first = reg.momentum_beta_trusted(q1, v1)
    second = reg.momentum_beta_trusted(q2, v2)
    assert np.shares_memory(first[0], second[0])
