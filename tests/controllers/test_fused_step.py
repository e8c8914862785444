"""The composite update's fused step: the staged path's results, bit for bit, where it applies."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import fracpin as fp
from fracpin.controllers import fused_step
from fracpin.errors import SimulationDiverged

DT = 2e-4
FIELDS = ("q", "v", "tau", "theta", "e_i", "s", "alpha", "pe", "V")


def _paper_controller(gain: str, alphas: list[float], **options: Any) -> Any:
    robot = fp.load_robot("planar_2link")
    paper = fp.paper
    settings: dict[str, Any] = {
        "parametrization": paper.paper_parametrization(robot),
        "theta0": paper.THETA0,
        "theta_true": paper.THETA_STAR,
        **options,
    }
    return fp.CompositeAdaptiveController(
        robot, paper.LAMBDA, paper.KD, paper.GAMMA, paper.LAM_F, alphas=alphas, dt=DT, gain=gain,
        **settings,
    )  # fmt: skip


def _run(controller: Any, duration: float = 0.3) -> fp.SimulationResult:
    paper = fp.paper
    return fp.simulate(
        controller.robot, controller, paper.trajectory(), duration, DT, q0=paper.Q0,
        progress=False,
    )  # fmt: skip


def _assert_same(a: fp.SimulationResult, b: fp.SimulationResult) -> None:
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    for key, value in b.extras.items():
        np.testing.assert_array_equal(a.extras[key], value, err_msg=key)


def _count_fused_steps(monkeypatch: pytest.MonkeyPatch) -> dict[str, int]:
    """Count the fused steps from now on (in ``["n"]``)."""
    calls = {"n": 0}
    original = fused_step.FusedStep.__call__

    def counted(self: Any, *args: Any) -> Any:
        calls["n"] += 1
        return original(self, *args)

    monkeypatch.setattr(fused_step.FusedStep, "__call__", counted)
    return calls


@pytest.mark.parametrize("gain", ["least_squares", "constant"])
@pytest.mark.parametrize("alphas", [[1.0, 0.7, 0.5], [0.7]])
def test_fused_step_gives_the_staged_path_bit_for_bit(gain: str, alphas: list[float]) -> None:
    """Paper case, 0.3 s: every recorded row is that of the staged path, to the last bit."""
    fused, staged = _paper_controller(gain, alphas), _paper_controller(gain, alphas)
    staged._fused.available = False
    assert fused._fused.available
    _assert_same(_run(fused), _run(staged))


def test_fused_step_runs_where_the_selector_neither_samples_nor_refreshes(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """With 2 ms sampling at dt = 0.2 ms, nine steps in ten are fused (the first two staged)."""
    calls = _count_fused_steps(monkeypatch)
    _run(_paper_controller("least_squares", [1.0, 0.5]), duration=0.1)
    steps = round(0.1 / DT) + 1
    assert calls["n"] == steps - (steps // 10 + 1) - 1


def test_the_torque_with_reused_input_buffers_is_that_of_fresh_arrays() -> None:
    """The fused step keeps no reference to its inputs: one buffer rewritten each step."""
    traj = fp.paper.trajectory()
    a, b = (
        _paper_controller("least_squares", [1.0, 0.5]),
        _paper_controller("least_squares", [1.0, 0.5]),
    )
    rng = np.random.default_rng(7)
    q_buf, v_buf = np.empty(2), np.empty(2)
    for k in range(60):
        t = k * DT
        q, v = 0.01 * rng.standard_normal(2), 0.1 * rng.standard_normal(2)
        q_d, v_d, a_d = traj(t)
        q_buf[:], v_buf[:] = q, v
        tau_a = a.update(t, q_buf, v_buf, q_d, v_d, a_d)
        q_buf[:], v_buf[:] = 1e3, -1e3  # overwritten before the next step
        tau_b = b.update(t, q.copy(), v.copy(), q_d, v_d, a_d)
        np.testing.assert_array_equal(tau_a, tau_b)
    np.testing.assert_array_equal(a.theta, b.theta)


@pytest.mark.parametrize(
    "options",
    [{"friction": "viscous+coulomb"}, {"delay": 1}, {"integration": "implicit_euler"}],
    ids=["coulomb columns", "delay", "implicit Euler"],
)
def test_what_the_fused_step_does_not_cover_takes_the_staged_path(
    options: dict[str, Any], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Per-joint columns, a delay or another integration: never fused, the run completes."""
    calls = _count_fused_steps(monkeypatch)
    robot, paper = fp.load_robot("planar_2link"), fp.paper
    ctrl = fp.CompositeAdaptiveController(
        robot, paper.LAMBDA, paper.KD, 1.0, paper.LAM_F, alphas=[1.0, 0.5], dt=DT, **options
    )
    assert _run(ctrl, duration=0.02).complete
    assert calls["n"] == 0


def test_a_non_finite_estimate_on_a_fused_step_raises_simulation_diverged() -> None:
    """An infinite estimate met by the fused step: the controller's divergence error."""
    ctrl = _paper_controller("least_squares", [1.0, 0.5])
    traj = fp.paper.trajectory()
    q, v = np.array(fp.paper.Q0, dtype=float), np.zeros(2)
    for k in range(3):
        ctrl.update(k * DT, q, v, *traj(k * DT))
    assert ctrl._fused.ready()
    ctrl._theta = np.full(ctrl.dim, np.inf)
    with pytest.raises(SimulationDiverged, match="diverged"):
        ctrl.update(3 * DT, q, v, *traj(3 * DT))


def test_a_least_squares_step_that_is_not_positive_definite_falls_back_as_the_staged_one() -> None:
    """An indefinite information matrix: the same numpy fallback on both paths, bit for bit."""
    traj = fp.paper.trajectory()
    a, b = (
        _paper_controller("least_squares", [1.0, 0.5]),
        _paper_controller("least_squares", [1.0, 0.5]),
    )
    b._fused.available = False
    q, v = np.array(fp.paper.Q0, dtype=float), np.zeros(2)
    for k in range(3):
        for ctrl in (a, b):
            ctrl.update(k * DT, q, v, *traj(k * DT))
    for ctrl in (a, b):
        ctrl.adaptation.P_inv = -np.eye(ctrl.dim)
    assert a._fused.ready()
    tau_a = a.update(3 * DT, q, v, *traj(3 * DT))
    tau_b = b.update(3 * DT, q, v, *traj(3 * DT))
    np.testing.assert_array_equal(tau_a, tau_b)
    np.testing.assert_array_equal(a.theta, b.theta)
    np.testing.assert_array_equal(a.adaptation.P_inv, b.adaptation.P_inv)
