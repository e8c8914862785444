"""Tests of fracpin.simulation.mujoco_plant: MuJoCo compiled from the URDF, against Pinocchio."""

from __future__ import annotations

import copy
import importlib
import json

import numpy as np
import pytest

import fracpin as fp
from _sim_helpers import rotor_urdf
from fracpin.identification.physical import perturbed_robot
from fracpin.simulation import mujoco_plant
from fracpin.simulation.mujoco_plant import MujocoPlant
from fracpin.simulation.pinocchio_plant import PinocchioPlant
from fracpin.studies.experiment import prepare

mujoco = pytest.importorskip("mujoco")

INERTIA = 0.05


def _mass_and_bias(plant: MujocoPlant, q: np.ndarray, v: np.ndarray):
    plant.reset(q, v)
    mujoco.mj_forward(plant.model, plant.data)
    M = np.zeros((plant.nv, plant.nv))
    mujoco.mj_fullM(plant.model, plant.data, M)
    return M, np.array(plant.data.qfrc_bias)


@pytest.mark.parametrize("name", ["ur5", "panda", "kinova"])
def test_mass_matrix_and_bias_equal_pinocchio(name):
    """MuJoCo's M(q) and C v + g equal Pinocchio's at seeded states (fingers locked, continuous)."""
    robot = fp.load_robot(name)
    plant = MujocoPlant(robot)
    assert plant.inertias == "urdf"
    rng = np.random.default_rng(3)
    for _ in range(3):
        q = robot.random_configuration(rng)
        v = rng.uniform(-1.0, 1.0, robot.nv)
        M, bias = _mass_and_bias(plant, q, v)
        np.testing.assert_allclose(M, robot.mass_matrix(q), rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(bias, robot.inverse_dynamics(q, v, 0 * v), rtol=0, atol=1e-11)
        np.testing.assert_allclose(plant.q, q, rtol=0.0, atol=1e-14)  # (cos, sin) round trip


def test_locked_fingers_away_from_zero_and_other_inertias():
    """Fingers locked open and inertias other than the URDF's: MuJoCo takes the robot's."""
    robot = fp.load_robot(
        "panda", locked_joints={"panda_finger_joint1": 0.03, "panda_finger_joint2": 0.01}
    )
    assert robot.locked_joints == {"panda_finger_joint1": 0.03, "panda_finger_joint2": 0.01}
    truth = perturbed_robot(robot, spread=0.3, seed=1)
    plant = MujocoPlant(truth, armature=0.05)
    assert plant.inertias == "robot"
    q = truth.random_configuration(0)
    M, _ = _mass_and_bias(plant, q, np.zeros(truth.nv))
    np.testing.assert_allclose(M, truth.mass_matrix(q) + 0.05 * np.eye(7), rtol=0, atol=1e-12)


def test_damping_and_frictionloss_are_viscous_and_coulomb():
    """On a rotor, MuJoCo damping decays v exponentially; frictionloss decelerates at F_c/J."""
    robot = fp.Robot.from_urdf(rotor_urdf(INERTIA))
    t = np.arange(1, 201) * 1e-3  # the dry friction stops it at 0.24 s
    for options, expected in (
        ({"damping": 0.3, "armature": 0.02}, 2.0 * np.exp(-0.3 * t / (INERTIA + 0.02))),
        ({"frictionloss": 0.5, "armature": 0.01}, 2.0 - 0.5 * t / (INERTIA + 0.01)),
    ):
        plant = MujocoPlant(robot, **options)
        plant.reset([0.0], [2.0])
        v = []
        for _ in t:
            plant.step([0.0], 1e-3)
            v.append(plant.v[0])
        np.testing.assert_allclose(v, expected, rtol=1e-10)


def test_torque_limits_and_blow_up(tmp_path, monkeypatch):
    """Saturation at the URDF effort; a blown-up state reads as NaN (MuJoCo would reset it)."""
    monkeypatch.chdir(tmp_path)  # MuJoCo logs its warning to MUJOCO_LOG.TXT in the cwd
    plant = MujocoPlant(fp.Robot.from_urdf(rotor_urdf(INERTIA, effort=7.0)), torque_limits=True)
    plant.reset([0.0], [0.0])
    np.testing.assert_array_equal(plant.step([100.0], 1e-3), [7.0])
    assert plant.v[0] == pytest.approx(7.0 / INERTIA * 1e-3, rel=1e-12)
    plant = MujocoPlant(fp.Robot.from_urdf(rotor_urdf(INERTIA)))
    plant.reset([0.0], [0.0])
    plant.step([1e300], 1e-3)
    assert np.isnan(plant.q).all()
    assert np.isnan(plant.v).all()


def test_geometry_kept_compiles_collision_meshes():
    """geometry=True keeps the collision meshes (package:// resolved to absolute paths)."""
    plant = MujocoPlant(fp.load_robot("ur5"), geometry=True)
    assert plant.model.ngeom > 0
    assert MujocoPlant(fp.load_robot("ur5")).model.ngeom == 0
    json.dumps(plant.describe())


def test_missing_mujoco_names_the_extra(monkeypatch):
    """Without MuJoCo installed, MujocoPlant says to install fracpin[mujoco]."""
    real = importlib.import_module

    def fake(name, *args):
        if name == "mujoco":
            raise ImportError("No module named 'mujoco'")
        return real(name, *args)

    monkeypatch.setattr(mujoco_plant.importlib, "import_module", fake)
    with pytest.raises(fp.MissingDependencyError, match=r"fracpin\[mujoco\]"):
        MujocoPlant(fp.load_robot("planar_2link"))


@pytest.mark.parametrize(
    ("kwargs", "error", "name"),
    [
        ({"integrator": "leapfrog"}, fp.ParameterError, "integrator"),
        ({"timestep": -1e-3}, fp.ParameterError, "timestep"),
        ({"damping": [1.0]}, fp.DimensionError, "damping"),
        ({"frictionloss": -0.5}, fp.ParameterError, "frictionloss"),
    ],
)
def test_bad_settings_are_named(kwargs, error, name):
    """Each bad setting raises its FracpinError naming the argument."""
    with pytest.raises(error) as info:
        MujocoPlant(fp.load_robot("planar_2link"), **kwargs)
    assert info.value.name == name


def test_robot_without_urdf_text_is_refused():
    """A robot without URDF text raises a ParameterError saying MuJoCo needs the URDF."""
    robot = copy.copy(fp.load_robot("planar_2link"))
    robot._document = None  # as a robot built from a bare Pinocchio model
    with pytest.raises(fp.ParameterError, match="URDF"):
        MujocoPlant(robot)


@pytest.mark.slow
def test_same_controller_same_estimate_on_both_plants():
    """UR5, ideal joints, RK4 at 2e-4 s on both: theta after 5 s agrees to 1e-6 relative."""
    robot = fp.load_robot("ur5")
    setup = prepare(robot, dt=1e-3, seed=0, trajectory="cosine")
    thetas = []
    for plant in (PinocchioPlant(robot, timestep=2e-4), MujocoPlant(robot, timestep=2e-4)):
        result = fp.simulate(
            setup.model, setup.controller, setup.trajectory, 5.0, 1e-3, plant=plant,
            q0=setup.q0, progress=False,
        )  # fmt: skip
        thetas.append(result.theta[-1])
    gap = np.linalg.norm(thetas[0] - thetas[1]) / np.linalg.norm(thetas[0])
    assert gap < 1e-6
    assert np.linalg.norm(thetas[0] - setup.theta0) > 1e-3 * np.linalg.norm(setup.theta0)
