"""Tests for fracpin.controllers.state_prediction: the state now from a late one and the torques."""

from __future__ import annotations

import numpy as np
import pytest

import fracpin as fp
from fracpin.controllers.state_prediction import StatePredictor
from fracpin.simulation.plant import RK4Plant

DT = 1e-3


@pytest.mark.parametrize("name", ["planar_2link", "ur5"])
def test_prediction_with_the_plant_model_is_the_plant_state(name):
    """Model = plant: d midpoint steps over the held torques land on the plant's state (1e-7)."""
    robot = fp.load_robot(name)
    rng = np.random.default_rng(3)
    plant = RK4Plant(robot, timestep=DT / 10)
    q0 = robot.neutral() + 0.3 * rng.standard_normal(robot.nq)
    v0 = rng.standard_normal(robot.nv)
    plant.reset(q0, v0)
    torques = [robot.inverse_dynamics(q0, v0, np.zeros(robot.nv)) + rng.standard_normal(robot.nv)
               for _ in range(3)]  # fmt: skip
    for tau in torques:
        plant.step(tau, DT)
    q, v = StatePredictor(robot, DT).predict(q0, v0, torques)
    assert np.abs(q - plant.q).max() < 1e-7
    assert np.abs(v - plant.v).max() < 1e-6 * max(1.0, np.abs(plant.v).max())
    late = np.abs(q0 - plant.q).max()
    assert late > 1e3 * np.abs(q - plant.q).max()  # the late state was far off


def test_no_torque_returns_copies_and_inputs_are_not_kept():
    """No torque held: copies of the measurement; the inputs are never modified."""
    robot = fp.load_robot("planar_2link")
    predictor = StatePredictor(robot, DT)
    q, v = robot.neutral(), np.ones(2)
    q_hat, v_hat = predictor.predict(q, v, [])
    np.testing.assert_array_equal(v_hat, v)
    q_hat[:] = 5.0
    np.testing.assert_array_equal(q, robot.neutral())
    tau = np.ones(2)
    predictor.predict(q, v, [tau])
    np.testing.assert_array_equal(v, np.ones(2))
    np.testing.assert_array_equal(tau, np.ones(2))


def test_bad_period_is_named():
    """A non-positive dt: ParameterError naming dt."""
    with pytest.raises(fp.ParameterError, match="dt"):
        StatePredictor(fp.load_robot("planar_2link"), 0.0)
