"""Tests of fracpin.identification.handoff: theta0 and P(0) for the composite controller."""

from __future__ import annotations

import numpy as np
import pytest

import fracpin as fp
from _ident_logs import inverse_dynamics_log
from fracpin.errors import ParameterError
from fracpin.identification.handoff import controller_start
from fracpin.identification.offline import IdentificationResult, identify
from fracpin.identification.physical import perturbed_robot
from fracpin.identification.smoothing import edge_samples, zero_phase_velocity

LAM = 30.0


@pytest.fixture(scope="module")
def case() -> tuple[IdentificationResult, dict, fp.Robot]:
    """A perturbed vertical 2-link arm identified from a 3 s exact log, no held-out part."""
    robot = fp.load_robot("planar_2link_vertical")
    plant = perturbed_robot(robot, 0.3, seed=5)
    log = inverse_dynamics_log(plant, 3.0)
    result = identify(
        robot, log, friction=None, armature="known", torque="sampled", holdout=0.0, lam=LAM
    )
    return result, log, plant


def test_theta0_is_the_estimate_in_the_controllers_parameters(case) -> None:
    """theta0 equals the plant's base parameters (exact log) in BaseParameters of the model."""
    result, _, plant = case
    start = controller_start(result)
    base = fp.BaseParameters(start.robot)
    np.testing.assert_allclose(
        start.theta0, base.from_standard(plant.parameters), rtol=1e-4, atol=1e-5
    )


def test_information_equals_the_controllers_own_filtered_regressor(case) -> None:
    """P(0)^-1 is dt * sum W^T W of a FilteredRegressor run over the same (smoothed) log."""
    result, log, _ = case
    start = controller_start(result, ridge=1e-12)
    dt = result.dt
    edge = edge_samples(20.0, dt)
    q, v = zero_phase_velocity(log["q"], dt, 20.0)
    q, v = q[edge:-edge], v[edge:-edge]
    filtered = fp.FilteredRegressor(start.robot, start.parametrization, 1.0, LAM, dt)
    information = np.zeros_like(start.information)
    for k in range(q.shape[0]):
        W, _ = filtered.update(q[k], v[k], np.zeros(2))
        information += dt * W[0].T @ W[0]
    np.testing.assert_allclose(start.information, information, rtol=1e-9)


def test_gain_is_spd_and_scales_with_the_weight(case) -> None:
    """Gamma is SPD; half the weight doubles it (up to the ridge)."""
    result, _, _ = case
    full = controller_start(result, ridge=1e-12)
    half = controller_start(result, weight=0.5, ridge=1e-12)
    assert np.all(np.linalg.eigvalsh(full.Gamma) > 0.0)
    np.testing.assert_allclose(half.Gamma, 2.0 * full.Gamma, rtol=1e-6)


def test_controller_runs_from_the_start(case) -> None:
    """A least-squares composite controller built from the start runs and keeps theta finite."""
    result, _, _ = case
    start = controller_start(result)
    controller = fp.CompositeAdaptiveController(
        start.robot,
        Lambda=5.0,
        KD=20.0,
        Gamma=start.Gamma,
        theta0=start.theta0,
        lam_f=LAM,
        dt=1e-3,
        gain="least_squares",
    )
    q = start.robot.neutral()
    for k in range(20):
        controller.update(k * 1e-3, q, np.zeros(2), q, np.zeros(2), np.zeros(2))
    assert np.all(np.isfinite(controller.theta))


def test_bad_weight_is_refused(case) -> None:
    """Weight outside (0, 1] raises ParameterError."""
    result, _, _ = case
    with pytest.raises(ParameterError, match="weight"):
        controller_start(result, weight=2.0)
