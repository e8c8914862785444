"""Tests of fracpin.controllers.computed_torque (eq. 14 and its closed loop, eq. 15)."""

from __future__ import annotations

import numpy as np
import pytest

import fracpin as fp
from _closed_loop import run_closed_loop
from fracpin.controllers import ComputedTorqueController, Controller, computed_torque


def _hold(q_d: np.ndarray):
    def traj(t: float):
        return q_d, np.zeros_like(q_d), np.zeros_like(q_d)

    return traj


def test_exact_model_error_decays_as_exp_minus_lambda_t() -> None:
    """With the plant's own parameters and s(0) = 0, e(t) = e(0) exp(-20 t) (eq. 15)."""
    robot = fp.load_robot("planar_2link")
    ctrl = ComputedTorqueController(robot, Lambda=np.diag([20.0, 20.0]), KD=np.diag([300.0, 300.0]))
    e0 = np.array([0.3, -0.2])
    q_d = np.array([0.4, 0.9])
    run = run_closed_loop(robot, ctrl, _hold(q_d), 0.3, 2e-4, q0=q_d + e0, v0=-20.0 * e0)
    expected = e0 * np.exp(-20.0 * run.t)[:, None]
    assert np.abs(run.e - expected).max() < 2e-3 * np.abs(e0).max()
    rate = -np.polyfit(run.t[50:], np.log(np.abs(run.e[50:, 0])), 1)[0]
    assert rate == pytest.approx(20.0, rel=0.01)


def test_torque_is_model_inverse_dynamics_on_the_reference() -> None:
    """Tau = M ar + C vr + g - KD s, with M, C, g of the model."""
    robot = fp.load_robot("double_pendulum")
    rng = np.random.default_rng(3)
    ctrl = ComputedTorqueController(robot, Lambda=5.0, KD=np.diag([7.0, 9.0]))
    q, q_d = robot.random_configuration(rng), robot.random_configuration(rng)
    v, v_d, a_d = (rng.standard_normal(robot.nv) for _ in range(3))
    tau = ctrl.update(0.0, q, v, q_d, v_d, a_d)
    e = robot.difference(q_d, q)
    s = v - v_d + 5.0 * e
    v_r, a_r = v_d - 5.0 * e, a_d - 5.0 * (v - v_d)
    expected = (
        robot.mass_matrix(q) @ a_r
        + robot.coriolis_matrix(q, v) @ v_r
        + robot.gravity(q)
        - np.diag([7.0, 9.0]) @ s
    )
    np.testing.assert_allclose(tau, expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(ctrl.diagnostics["s"], s, rtol=1e-12)
    assert isinstance(ctrl, Controller)
    assert ctrl.theta.shape == (0,)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"Lambda": -1.0, "KD": 1.0}, "Lambda"),
        ({"Lambda": 1.0, "KD": [[1.0, 2.0], [0.0, 1.0]]}, "KD"),
        ({"Lambda": 1.0, "KD": np.ones(3)}, "KD"),
    ],
)
def test_bad_gains_are_named(kwargs: dict, name: str) -> None:
    """Non-SPD, non-symmetric or wrongly sized gains raise a FracpinError naming the gain."""
    robot = fp.load_robot("planar_2link")
    with pytest.raises(fp.FracpinError) as info:
        ComputedTorqueController(robot, **kwargs)
    assert info.value.name == name


def test_nan_target_is_named() -> None:
    """A NaN in the desired velocity raises NonFiniteError naming v_d."""
    robot = fp.load_robot("planar_2link")
    ctrl = ComputedTorqueController(robot, 20.0, 300.0)
    z = np.zeros(2)
    with pytest.raises(fp.NonFiniteError) as info:
        ctrl.update(0.0, z, z, z, np.array([0.0, np.nan]), z)
    assert info.value.name == "v_d"


def test_docstrings_name_the_law_that_is_implemented():
    """The law is Slotine and Li's with the model's parameters, not the paper's eq. (14)."""
    module_doc = computed_torque.__doc__ or ""
    assert "Slotine and Li" in module_doc.splitlines()[0]
    assert "eq. 14" not in module_doc.splitlines()[0]
    assert "*not* the paper's eq. (14)" in module_doc
    assert "eq. (14)" not in (ComputedTorqueController.__doc__ or "")
