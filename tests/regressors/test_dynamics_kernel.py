"""Tests of fracpin.regressors.dynamics_kernel: the compiled ABA equals pinocchio.aba."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import fracpin as fp
from _plant_cases import compiled_plant_case, plant_robot, relative
from fracpin.regressors.dynamics_kernel import (
    _PLAIN,
    forward_dynamics,
    plant_table,
    work_array,
)

ROBOTS = [
    "planar_2link",
    "planar_2link_vertical",
    "rrp_3dof",
    "ur5",
    "panda",
    "kinova",
    "skew",
    "massless",
    "chain_32",
]


@pytest.mark.parametrize("name", ROBOTS)
def test_forward_dynamics_equals_pinocchio_aba_with_armature_and_friction(name: str) -> None:
    """The compiled ABA gives pin.aba (model.armature set, tau minus friction) to 1e-12."""
    robot = plant_robot(name)
    table, reference, rng = compiled_plant_case(robot)
    work = work_array(table)
    out = np.empty(robot.nv)
    worst = 0.0
    for _ in range(30):
        q = robot.random_configuration(rng)
        v, tau = 2.0 * rng.standard_normal((2, robot.nv))
        forward_dynamics(table, work, q, v, tau, out)
        worst = max(worst, relative(out, reference(q, v, tau)))
    assert worst < 1e-12


def test_forward_dynamics_equals_mass_matrix_solve() -> None:
    """Gravity included: (M + diag(I_a)) a + C v + g = tau on the vertical arm."""
    robot = fp.load_robot("planar_2link_vertical")
    armature = np.array([0.03, 0.07])
    z = np.zeros(2)
    table = plant_table(robot.model, armature, z, z, 0.0)
    work = work_array(table)
    rng = np.random.default_rng(1)
    out = np.empty(2)
    for _ in range(10):
        q, v, tau = rng.standard_normal((3, 2))
        forward_dynamics(table, work, q, v, tau, out)
        mass = robot.mass_matrix(q) + np.diag(armature)
        expected = np.linalg.solve(mass, tau - robot.inverse_dynamics(q, v, z))
        np.testing.assert_allclose(out, expected, rtol=1e-12, atol=1e-12)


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


def _tree_model() -> pin.Model:
    """A branched tree: a -z revolute and a skew prismatic on one body, a continuous joint below."""
    rng = np.random.default_rng(7)
    model = pin.Model()

    def body(parent: int, joint: pin.JointModel, name: str) -> int:
        rotation = pin.rpy.rpyToMatrix(*rng.uniform(-1.0, 1.0, 3))
        placement = pin.SE3(rotation, rng.uniform(-0.3, 0.3, 3))
        index = model.addJoint(parent, joint, placement, name)
        inertia = pin.Inertia.Random()
        model.appendBodyToJoint(index, inertia, pin.SE3.Identity())
        return index

    root = body(0, pin.JointModelRZ(), "root")
    down = body(root, pin.JointModelRevoluteUnaligned(np.array([0.0, 0.0, -1.0])), "down")
    skew = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    body(root, pin.JointModelPrismaticUnaligned(skew), "slide")
    body(down, pin.JointModelRUBX(), "wheel")
    body(down, pin.JointModelRevoluteUnaligned(-skew), "wrist")
    return model


def test_forward_dynamics_on_a_branched_tree_equals_pinocchio_aba() -> None:
    """Two children of one body, -z and skew axes, prismatic and continuous joints: 1e-12."""
    model = _tree_model()
    rng = np.random.default_rng(3)
    armature, viscous, coulomb = rng.uniform(0.0, 0.2, (3, model.nv))
    model.armature = armature
    data = model.createData()
    table = plant_table(model, armature, viscous, coulomb, 0.0)
    work, out = work_array(table), np.empty(model.nv)
    worst = 0.0
    for _ in range(30):
        q = pin.integrate(model, pin.neutral(model), 3.0 * rng.standard_normal(model.nv))
        v, tau = 2.0 * rng.standard_normal((2, model.nv))
        forward_dynamics(table, work, q, v, tau, out)
        expected = pin.aba(model, data, q, v, tau - (viscous * v + coulomb * np.sign(v)))
        worst = max(worst, relative(out, np.asarray(expected)))
    assert worst < 1e-12


def test_the_plain_placement_path_equals_the_general_one() -> None:
    """Bodies whose placement is a pure translation (R = Rz(q)) give what the general path gives."""
    robot = fp.load_robot("planar_2link")
    table, _, rng = compiled_plant_case(robot)
    assert np.all(table[:-1, _PLAIN] == 1.0)
    general = table.copy()
    general[:-1, _PLAIN] = 0.0
    work, out, out_general = work_array(table), np.empty(2), np.empty(2)
    for _ in range(10):
        q = robot.random_configuration(rng)
        v, tau = rng.standard_normal((2, 2))
        forward_dynamics(table, work, q, v, tau, out)
        forward_dynamics(general, work, q, v, tau, out_general)
        np.testing.assert_allclose(out, out_general, rtol=1e-14, atol=1e-14)
