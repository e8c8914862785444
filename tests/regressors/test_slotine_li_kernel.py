"""Tests for fracpin.regressors.slotine_li_kernel: the compiled pass equals Pinocchio's."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import fracpin as fp
from _urdf_samples import SKEW_ARM
from fracpin.regressors.momentum_kernel import describe
from fracpin.regressors.slotine_li_kernel import slotine_li_kernel, slotine_li_work
from fracpin.robots.chain import chain_robot

#: Catalogue robots: revolute, prismatic (rrp_3dof) and continuous joints (kinova).
ROBOTS = ["planar_2link", "planar_2link_vertical", "rrp_3dof", "ur5", "panda", "kinova"]


def load(name: str) -> fp.Robot:
    if name == "chain_32":
        return chain_robot(32)
    if name == "skew":
        return fp.Robot.from_urdf(SKEW_ARM)
    return fp.load_robot(name)


def states(robot: fp.Robot, seed: int, count: int = 20):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        q = robot.random_configuration(rng)
        v, vr, ar = 2.0 * rng.standard_normal((3, robot.nv))
        yield q, v, vr, ar


def polarisation(robot: fp.Robot, q, v, vr, ar) -> np.ndarray:
    """Pinocchio's two-call polarisation Y(q, v+, ar) - Y0(q, v-, 0) (the reference)."""
    model = robot.model
    model0 = model.copy()
    model0.gravity = pin.Motion.Zero()
    Y = pin.computeJointTorqueRegressor(model, model.createData(), q, 0.5 * (v + vr), ar)
    zero = np.zeros(robot.nv)
    return Y - pin.computeJointTorqueRegressor(model0, model0.createData(), q, 0.5 * (v - vr), zero)


def relative(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / max(1e-300, float(np.linalg.norm(b))))


@pytest.mark.parametrize("name", [*ROBOTS, "chain_32", "skew"])
def test_kernel_equals_pinocchio_polarisation(name: str) -> None:
    """The compiled regressor equals the two torque-regressor calls to 1e-12 (norm-wise)."""
    robot = load(name)
    static = describe(robot.model)
    assert static is not None
    out = np.full((robot.nv, 10 * robot.nbodies), np.nan)  # every entry written
    work = slotine_li_work(robot.nbodies)
    reg = fp.Regressor(robot)
    worst = 0.0
    for q, v, vr, ar in states(robot, 1):
        expected = polarisation(robot, q, v, vr, ar)
        slotine_li_kernel(static, q, v, vr, ar, out, work)
        through_regressor = reg.slotine_li(q, v, vr, ar)
        worst = max(worst, relative(out, expected), relative(through_regressor, expected))
    assert worst < 1e-12


@pytest.mark.parametrize("name", [*ROBOTS, "skew"])
def test_identities_with_the_true_parameters(name: str) -> None:
    """Y(q,v,v,a) pi = rnea(q,v,a) and Y(q,v,vr,ar) pi = M ar + C(q,v) vr + g, to 1e-10."""
    robot = load(name)
    model = robot.model.copy()
    model.armature = np.zeros(robot.nv)  # the regressor's rigid-body dynamics only
    data = model.createData()
    reg = fp.Regressor(robot)
    pi = robot.parameters
    worst = 0.0
    for q, v, vr, ar in states(robot, 2):
        tau = pin.rnea(model, data, q, v, ar)
        worst = max(worst, relative(reg.slotine_li(q, v, v, ar) @ pi, tau))
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        C = pin.computeCoriolisMatrix(model, data, q, v)
        g = pin.computeGeneralizedGravity(model, data, q)
        worst = max(worst, relative(reg.slotine_li(q, v, vr, ar) @ pi, M @ ar + C @ vr + g))
    assert worst < 1e-10


def test_reused_input_buffers_give_fresh_results() -> None:
    """Inputs overwritten in place between calls: each call sees its own values, keeps none."""
    robot = fp.load_robot("panda")
    reg = fp.Regressor(robot)
    q, v, vr, ar = (np.empty(robot.nq), *np.empty((3, robot.nv)))
    for state in states(robot, 3, 5):
        for buffer, value in zip((q, v, vr, ar), state, strict=True):
            buffer[:] = value
        Y = reg.slotine_li_trusted(q, v, vr, ar)
        kept = Y.copy()
        np.testing.assert_array_equal(kept, reg.slotine_li(*(x.copy() for x in state)))
        for buffer in (q, v, vr, ar):  # the inputs change, the result does not
            buffer[:] = np.nan
        np.testing.assert_array_equal(Y, kept)
        assert not any(np.shares_memory(Y, x) for x in (q, v, vr, ar))


def test_trusted_returns_its_buffer_checked_call_a_copy() -> None:
    """slotine_li_trusted reuses the regressor's buffer; slotine_li's arrays survive later calls."""
    robot = fp.load_robot("ur5")
    reg = fp.Regressor(robot)
    (q1, v1, vr1, ar1), (q2, v2, vr2, ar2) = states(robot, 4, 2)
    first = reg.slotine_li(q1, v1, vr1, ar1)
    kept = first.copy()
    second = reg.slotine_li(q2, v2, vr2, ar2)
    np.testing.assert_array_equal(first, kept)
    assert not np.shares_memory(first, second)
    a = reg.slotine_li_trusted(q1, v1, vr1, ar1)
    b = reg.slotine_li_trusted(q2, v2, vr2, ar2)
    assert a is b  # overwritten by the next call
    np.testing.assert_array_equal(b, second)


def test_per_joint_columns_are_appended_in_a_new_array() -> None:
    """With friction and armature columns: the kernel's block, then the terms' columns, new."""
    robot = fp.load_robot("panda")
    reg = fp.Regressor(robot, friction="viscous+coulomb", armature="identify")
    plain = fp.Regressor(robot)
    for q, v, vr, ar in states(robot, 5, 5):
        Y = reg.slotine_li_trusted(q, v, vr, ar)
        assert Y.shape == (robot.nv, reg.nparams)
        np.testing.assert_array_equal(Y[:, : reg.nrigid], plain.slotine_li(q, v, vr, ar))
        np.testing.assert_array_equal(Y[:, reg.nrigid :], reg.terms.slotine_li(vr, ar))
        assert Y is not reg.slotine_li_trusted(q, v, vr, ar)


def test_halves_argument_does_not_change_the_compiled_result() -> None:
    """The sliding surface's (v +- vr)/2 rows give the same matrix as computing them here."""
    robot = fp.load_robot("ur5")
    reg = fp.Regressor(robot)
    for q, v, vr, ar in states(robot, 6, 5):
        halves = np.array([0.5 * (v + vr), 0.5 * (v - vr)])
        expected = reg.slotine_li_trusted(q, v, vr, ar).copy()
        np.testing.assert_array_equal(reg.slotine_li_trusted(q, v, vr, ar, halves), expected)


def test_uncompiled_regressor_keeps_pinocchio_path() -> None:
    """compiled=False gives Pinocchio's polarisation bit for bit, a new array each call."""
    robot = fp.load_robot("panda")
    reg = fp.Regressor(robot, compiled=False)
    assert reg._static is None
    for q, v, vr, ar in states(robot, 7, 3):
        Y = reg.slotine_li_trusted(q, v, vr, ar)
        np.testing.assert_array_equal(Y, polarisation(robot, q, v, vr, ar))
        assert Y is not reg.slotine_li_trusted(q, v, vr, ar)


def test_non_finite_input_still_raises() -> None:
    """NaN in v_r through the compiled pass raises NonFiniteError from the checked call."""
    robot = fp.load_robot("ur5")
    reg = fp.Regressor(robot)
    q, v, vr, ar = next(states(robot, 8, 1))
    vr[2] = np.nan
    with pytest.raises(fp.errors.NonFiniteError):
        reg.slotine_li(q, v, vr, ar)
