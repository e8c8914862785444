"""Tests for fracpin.controllers.sampling: the closed loop's fastest rate and the dt advice."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

import fracpin as fp
from fracpin.controllers.sampling import (
    closed_loop_rate,
    latency_feedback,
    period_hint,
    warn_if_coarse,
)


def test_rate_is_kd_over_the_smallest_inertia():
    """For diagonal M and K_D the rate is max K_D,i / M_ii, the worst of the configurations."""
    M1, M2 = np.diag([2.0, 0.5]), np.diag([4.0, 0.25])
    assert closed_loop_rate(np.array([10.0, 1.0]), [M1]) == pytest.approx(5.0)
    assert closed_loop_rate(1.0, [M1, M2]) == pytest.approx(4.0)
    assert closed_loop_rate(1.0, [np.full((2, 2), np.nan)]) is None


def test_hint_blames_dt_only_when_kd_is_not_resolved():
    """R dt > 1: use dt <= 0.5 / r; otherwise never "not the cause", but half the period."""
    coarse = period_hint(3000.0, 1e-3)
    assert "too coarse for KD/min eig(M) = 3000 1/s" in coarse
    assert "use dt ≤ 0.0001 s" in coarse
    resolved = period_hint(36.65, 0.02)  # fracpin simulate --robot ur5 --dt 0.02
    assert "not the cause" not in resolved
    assert "try dt = 0.01 s (half)" in resolved  # and --dt 0.01 runs
    assert "try dt = 0.01 s (half)" in period_hint(None, 0.02)


def test_constructor_warning_needs_every_configuration_unstable():
    """UR5 with K_D = 50 at 1 kHz warns; the same gain at 10 kHz, or a soft gain, does not."""
    robot = fp.load_robot("ur5")
    with pytest.warns(fp.FracpinWarning, match=r"rate × dt = .* > 2"):
        warn_if_coarse(50.0 * np.eye(6), robot, 1e-3, "Test")
    with warnings.catch_warnings():
        warnings.simplefilter("error", fp.FracpinWarning)
        warn_if_coarse(50.0 * np.eye(6), robot, 1e-4, "Test")
        warn_if_coarse(0.05 * np.eye(6), robot, 1e-3, "Test")


def test_latency_feedback_is_tau_y_gamma_y_over_kd():
    """One joint, one parameter: f = tau y^2 Gamma / K_D, the worst sample; 0 without latency."""
    regressors = [np.array([[2.0]]), np.array([[3.0]])]
    assert latency_feedback(4.0, regressors, np.array([0.5]), 1e-3) == pytest.approx(1.125e-3)
    assert latency_feedback(4.0, regressors, np.array([0.5]), 0.0) == 0.0


def test_latency_feedback_takes_matrix_gains_and_is_linear_in_gamma():
    """Diagonal Gamma as vector or matrix, K_D a matrix: the same f; f(c Gamma) = c f(Gamma)."""
    rng = np.random.default_rng(4)
    regressors = [rng.standard_normal((3, 5)) for _ in range(4)]
    gamma = 1.0 + rng.random(5)
    a = rng.standard_normal((3, 3))
    KD = a @ a.T + 3.0 * np.eye(3)
    f = latency_feedback(KD, regressors, gamma, 2e-3)
    assert latency_feedback(KD, regressors, np.diag(gamma), 2e-3) == pytest.approx(f, rel=1e-12)
    assert latency_feedback(KD, regressors, 0.1 * gamma, 2e-3) == pytest.approx(0.1 * f, rel=1e-12)
    worst = max(
        np.linalg.eigvals(np.linalg.solve(KD, Y @ np.diag(gamma) @ Y.T)).real.max()
        for Y in regressors
    )
    assert f == pytest.approx(2e-3 * worst, rel=1e-10)


def test_hint_names_the_delay_limit_only_under_a_delay():
    """A diverged loop with a late state points at fracpin.delay_scaling; without delay, not."""
    assert "delay_scaling" in period_hint(35.5, 1e-3, delay=1)
    assert "1 sample(s) late" in period_hint(35.5, 1e-3, delay=1)
    assert "delay_scaling" not in period_hint(35.5, 1e-3)
