"""Tests of fracpin.simulation.pinocchio_plant: friction, armature, saturation, the RK4 hold."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import fracpin as fp
from _sim_helpers import Torque, hold, rotor_urdf
from fracpin.simulation.pinocchio_plant import PinocchioPlant

INERTIA = 0.05


def _rotor() -> fp.Robot:
    return fp.Robot.from_urdf(rotor_urdf(INERTIA))


def _spin_down(plant: PinocchioPlant, v0: float, duration: float, dt: float) -> np.ndarray:
    plant.reset([0.0], [v0])
    velocities = [v0]
    for _ in range(round(duration / dt)):
        plant.step([0.0], dt)
        velocities.append(float(plant.v[0]))
    return np.array(velocities)


def test_viscous_friction_and_armature_decay_exponentially():
    """Viscous F_v on a rotor with armature: v(t) = v0 exp(-F_v t / (I + I_a))."""
    plant = PinocchioPlant(_rotor(), viscous=0.3, armature=0.02, timestep=2e-4)
    v = _spin_down(plant, 2.0, 1.0, 1e-3)
    t = np.arange(v.size) * 1e-3
    np.testing.assert_allclose(v, 2.0 * np.exp(-0.3 * t / (INERTIA + 0.02)), rtol=1e-10)


def test_exact_coulomb_friction_decelerates_at_a_constant_rate():
    """Coulomb F_c (exact sign) while v > 0: v(t) = v0 - F_c t / (I + I_a), RK4 exact."""
    plant = PinocchioPlant(_rotor(), coulomb=0.5, coulomb_smoothing=0.0, armature=0.01)
    v = _spin_down(plant, 3.0, 0.2, 1e-3)
    t = np.arange(v.size) * 1e-3
    np.testing.assert_allclose(v, 3.0 - 0.5 * t / (INERTIA + 0.01), rtol=0.0, atol=1e-12)


def test_smoothed_coulomb_friction_holds_the_rotor_at_rest():
    """With tanh(v/eps) the spun-down rotor stays within eps of rest."""
    plant = PinocchioPlant(_rotor(), coulomb=0.5, timestep=2e-4)  # the model's eps = 0.01
    v = _spin_down(plant, 1.0, 0.5, 1e-3)
    assert abs(v[-1]) < 1e-3
    friction = plant.friction_torque([1e-2, -1.0])
    np.testing.assert_allclose(friction, [0.5 * math.tanh(1.0), -0.5 * math.tanh(100.0)])


def test_torque_limits_saturate_at_the_urdf_effort():
    """torque_limits=True clips at the URDF effort; step returns the torque applied."""
    robot = fp.Robot.from_urdf(rotor_urdf(INERTIA, effort=7.0))
    plant = PinocchioPlant(robot, torque_limits=True)
    plant.reset([0.0], [0.0])
    applied = plant.step([100.0], 1e-3)
    np.testing.assert_array_equal(applied, [7.0])
    assert plant.v[0] == pytest.approx(7.0 / INERTIA * 1e-3, rel=1e-12)
    limited = PinocchioPlant(robot, torque_limits=2.0)
    np.testing.assert_array_equal(limited.step([-9.0], 1e-3), [-2.0])


def test_frictionless_plant_gives_the_run_of_the_robot_itself():
    """PinocchioPlant(robot, timestep=dt/n) is bit for bit simulate(plant=robot, substeps=n)."""
    robot = fp.load_robot("ur5")
    q0 = robot.neutral() + 0.3
    traj = hold(q0, robot.nv)
    ctrl = Torque(np.linspace(-2.0, 2.0, robot.nv))
    a = fp.simulate(robot, ctrl, traj, 0.2, 1e-3, plant=robot, substeps=4, progress=False)
    plant = PinocchioPlant(robot, timestep=2.5e-4)
    b = fp.simulate(robot, ctrl, traj, 0.2, 1e-3, plant=plant, progress=False)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.v, b.v)
    assert b.metadata["plant_settings"]["kind"] == "pinocchio"
    json.dumps(plant.describe())


def test_continuous_joints_stay_on_the_circle():
    """A kinova plant (continuous joints) integrates on the manifold: (cos, sin) stay unit."""
    robot = fp.load_robot("kinova")
    plant = PinocchioPlant(robot, viscous=0.5, timestep=5e-4)
    plant.reset(robot.neutral(), np.full(robot.nv, 0.5))
    for _ in range(50):
        plant.step(np.zeros(robot.nv), 1e-3)
    q = plant.q
    angles = [j.idx_q for j in robot.model.joints[1:] if j.nq == 2]
    np.testing.assert_allclose(np.hypot(q[angles], q[[i + 1 for i in angles]]), 1.0, atol=1e-12)


def test_reset_copies_the_callers_buffers():
    """Mutating the arrays given to reset (or read from q, v) does not move the plant."""
    plant = PinocchioPlant(_rotor())
    q, v = np.array([0.1]), np.array([0.2])
    plant.reset(q, v)
    q[:] = 5.0
    v[:] = 5.0
    plant.q[:] = 7.0
    assert (plant.q[0], plant.v[0]) == (0.1, 0.2)


@pytest.mark.parametrize(
    ("kwargs", "error", "name"),
    [
        ({"viscous": -1.0}, fp.ParameterError, "viscous"),
        ({"coulomb": [0.1, 0.2]}, fp.DimensionError, "coulomb"),
        ({"armature": np.nan}, fp.ParameterError, "armature"),
        ({"coulomb_smoothing": -1e-3}, fp.ParameterError, "coulomb_smoothing"),
        ({"torque_limits": 0.0}, fp.ParameterError, "torque_limits"),
        ({"timestep": 0.0}, fp.ParameterError, "timestep"),
    ],
)
def test_bad_settings_are_named(kwargs, error, name):
    """Each bad setting raises its FracpinError naming the argument."""
    with pytest.raises(error) as info:
        PinocchioPlant(_rotor(), **kwargs)
    assert info.value.name == name


def test_period_not_a_multiple_of_the_timestep_is_refused():
    """A control period that the RK4 step does not divide is a ParameterError, not a drift."""
    plant = PinocchioPlant(_rotor(), timestep=3e-4)
    with pytest.raises(fp.ParameterError, match="multiple"):
        plant.step([0.0], 1e-3)
    with pytest.raises(fp.ParameterError, match="Robot"):
        PinocchioPlant("ur5")  # type: ignore[arg-type]
