"""Tests of fracpin.simulation.plant: the RK4 step and the direct Pinocchio forward dynamics."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

from _sim_helpers import PD, PinRobot, Torque, hold, pendulum, planar_2link, sine_traj
from fracpin.simulation.simulator import simulate


def pendulum_energy(robot: PinRobot, q, v) -> float:
    pin.forwardKinematics(robot.model, robot.data, q, v)
    kinetic = pin.computeKineticEnergy(robot.model, robot.data, q, v)
    return kinetic + pin.computePotentialEnergy(robot.model, robot.data, q)


@pytest.mark.parametrize("continuous", [False, True])
def test_rk4_conserves_pendulum_energy_to_fourth_order(continuous):
    """A free pendulum (revolute or continuous joint) keeps its energy; error falls ~h^4."""
    joint = pin.JointModelRUBY() if continuous else None
    robot = pendulum(joint=joint)
    q0 = [math.cos(1.2), math.sin(1.2)] if continuous else [1.2]
    drift = []
    for dt in (1e-2, 5e-3):
        res = simulate(robot, Torque([0.0]), hold(q0, 1), 5.0, dt, q0=q0, v0=[0.0], progress=False)
        energy = np.array([pendulum_energy(robot, q, v) for q, v in zip(res.q, res.v, strict=True)])
        drift.append(np.abs(energy - energy[0]).max())
    assert drift[0] < 2e-7
    assert drift[0] / drift[1] > 12.0  # fourth order would give 16
    if continuous:  # the configuration stays on the unit circle
        np.testing.assert_allclose(np.hypot(res.q[:, 0], res.q[:, 1]), 1.0, atol=1e-12)


def test_fast_path_equals_the_robot_interface():
    """Calling pinocchio.aba directly gives the same run as plant.forward_dynamics."""

    class Wrapped:  # no .model: the simulator must use the methods
        def __init__(self, robot):
            self.inner = robot
            self.nq, self.nv = robot.nq, robot.nv

        def __getattr__(self, name):
            if name == "model":
                raise AttributeError(name)
            return getattr(self.inner, name)

    robot = planar_2link()
    a = simulate(robot, PD(2), sine_traj, 0.3, 1e-3, progress=False)
    b = simulate(Wrapped(robot), PD(2), sine_traj, 0.3, 1e-3, progress=False)
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-13)
