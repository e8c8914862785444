"""Tests for fracpin.viz.run_figures: the figures of one fracpin simulate run."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.figure import Figure

from fracpin.errors import DimensionError
from fracpin.simulation.result import SimulationResult
from fracpin.viz import run_figures


def make_run(n: int = 1001, dt: float = 1e-2) -> SimulationResult:
    """A 10 s run of a revolute + prismatic arm; estimate k converges at rate k + 1."""
    t = np.arange(n) * dt
    truth = np.array([2.0, -0.5, 0.1, 4.0, 1.0])
    decay = np.exp(-t[:, None] * np.array([5.0, 0.2, 3.0, 0.05, 1.0]))
    theta = truth * (1.0 + 0.5 * decay) + 1e-3 * np.sin(10 * t)[:, None]
    q_d = np.stack([np.sin(t), 0.1 * np.cos(t)], axis=1)
    rng = np.random.default_rng(0)
    return SimulationResult(
        t=t, q=q_d + 1e-3, v=np.zeros((n, 2)), q_d=q_d, v_d=np.zeros((n, 2)),
        tau=np.stack([20 * np.sin(t), 50 * np.cos(t)], axis=1), theta=theta,
        e_i=rng.normal(size=(n, 2)) * np.exp(-t)[:, None], s=np.exp(-t)[:, None] * np.ones(2),
        alpha=np.ones(n), pe=np.ones((n, 1)), V=np.exp(-2 * t),
        metadata={
            "robot": "rrp_3dof", "alphas": [1.0], "gain": "least_squares", "seed": 7,
            "joint_names": ["shoulder", "slide"], "position_units": ["rad", "m"],
            "effort_units": ["N·m", "N"], "parameter_names": ["m1", "mx1", "Izz1", "m2", "mx2"],
        },
        theta_true=truth,
    )  # fmt: skip


def visible(fig: Figure):
    return [ax for ax in fig.get_axes() if ax.get_visible()]


def test_title_names_robot_order_gain_and_seed():
    """Every figure's title carries the robot, the order(s), the gain and the seed."""
    run = make_run()
    assert run_figures.run_title(run, "Torques") == (
        "Torques: rrp_3dof, α = 1, least-squares gain, seed 7"
    )
    run.metadata["alphas"] = [1.0, 0.8]
    assert "bank α = 1, 0.8" in run_figures.run_title(run, "X")


def test_parameter_summary_names_and_ranks_the_errors():
    """Errors per named parameter, worst first, averaged over the window; the worst drawn."""
    run = make_run()
    fig = run_figures.plot_parameter_summary(run, run.theta_true, window=2.0, largest=2)
    top, bottom = visible(fig)
    labels = [tick.get_text() for tick in top.get_xticklabels()]
    assert labels[:2] == ["m2", "mx1"]  # the slowest to converge: rates 0.05 and 0.2
    assert sorted(labels) == sorted(run.metadata["parameter_names"])
    (dots,) = [line for line in top.get_lines() if line.get_marker() == "o"]
    mask = run.t >= run.t[-1] - 2.0
    expected = np.mean(np.abs(run.theta[mask, 3] - 4.0) / 4.0)
    assert dots.get_ydata()[0] == pytest.approx(expected)
    assert [line.get_label() for line in bottom.get_lines() if line.get_linestyle() == "-"] == [
        "m2",
        "mx1",
    ]
    assert "rrp_3dof" in fig.get_suptitle()
    with pytest.raises(DimensionError):
        run_figures.plot_parameter_summary(run, np.ones(3))


def test_joint_motion_draws_q_and_q_d_in_their_units():
    """Q against q_d per joint, in rad for the revolute joint and m for the prismatic one."""
    run = make_run()
    axes = visible(run_figures.plot_joint_motion(run))
    assert [ax.get_ylabel() for ax in axes] == ["shoulder [rad]", "slide [m]"]
    labels = [line.get_label() for line in axes[1].get_lines()]
    assert labels == ["q_d", "q"]
    np.testing.assert_allclose(axes[1].get_lines()[1].get_ydata(), run.q[:, 1])


def test_convergence_shows_v_s_and_e_i():
    """V(t), ‖s‖ and ‖e_i‖, each on a log axis; an unrecorded quantity is left out."""
    run = make_run()
    axes = visible(run_figures.plot_convergence(run))
    assert [ax.get_ylabel().split()[0] for ax in axes] == ["V", "‖s‖", "‖e_i‖"]
    assert all(ax.get_yscale() == "log" for ax in axes)
    np.testing.assert_allclose(axes[0].get_lines()[0].get_ydata(), run.V)
    run.V[:] = np.nan
    assert len(visible(run_figures.plot_convergence(run))) == 2


def test_torques_against_effort_limits():
    """Each torque with ± its URDF effort limit dashed and the peak as a share of it."""
    run = make_run()
    axes = visible(run_figures.plot_torques_against_limits(run, [40.0, 100.0]))
    lines = axes[1].get_lines()
    dashed = sorted(line.get_ydata()[0] for line in lines if line.get_linestyle() == "--")
    assert dashed == [-100.0, 100.0]
    assert axes[1].get_ylabel() == "slide [N]"
    assert "peak 50 % of the limit" in axes[1].get_title(loc="right")


def test_prediction_against_truth():
    """Held-out prediction: true dashed, predicted solid, the RMS error in the title."""
    run = make_run()
    t = np.linspace(0.0, 1.0, 50)
    true = np.stack([np.sin(t), np.cos(t)], axis=1)
    fig = run_figures.plot_prediction(run, t, true, 1.01 * true)
    assert "RMS error 1 %" in fig.get_suptitle()
    with pytest.raises(DimensionError):
        run_figures.plot_prediction(run, t, true, true[:, :1])
