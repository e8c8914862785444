"""Tests of fracpin.controllers.order_selection (PE measure and dwell time)."""

from __future__ import annotations

import itertools

import numpy as np

from fracpin.controllers import OrderSelector


def test_pe_measure_is_smallest_eigenvalue_of_forgotten_information() -> None:
    """rho_j = lambda_min(int e^{-mu(t-s)} W_j'W_j ds) for a constant W (closed form)."""
    dt, mu = 1e-3, 2.0
    W = np.stack([np.diag([1.0, 2.0]), np.diag([3.0, 0.5])])  # (2 orders, nv=2, dim=2)
    sel = OrderSelector([1.0, 0.5], 2, dt, pe_forgetting=mu, sample_period=dt, refresh_period=0.1)
    n = 1001
    for k in range(n):
        sel.update(k * dt, W)
    # Q after n samples: sum_{i<n} dt e^{-mu dt i} W'W
    factor = dt * (1 - np.exp(-mu * dt * n)) / (1 - np.exp(-mu * dt))
    np.testing.assert_allclose(sel.pe, factor * np.array([1.0, 0.25]), rtol=1e-9)


def test_switches_to_better_excited_order_after_dwell_only() -> None:
    """The order changes to the best-excited one, never sooner than the dwell time."""
    dt = 1e-3
    sel = OrderSelector([1.0, 0.5], 1, dt, dwell_time=0.3, pe_forgetting=5.0)
    weak, strong = np.array([[[1.0]], [[2.0]]]), np.array([[[2.0]], [[1.0]]])
    switches = []
    for k in range(1000):
        t = k * dt
        W = weak if t < 0.5 else strong  # order 1 better before 0.5 s, order 0 after
        before = sel.index
        if sel.update(t, W) != before:
            switches.append((t, sel.index))
    assert switches[0][1] == 1
    assert switches[0][0] >= 0.3 - 1e-12
    assert all(b[0] - a[0] >= 0.3 - 1e-12 for a, b in itertools.pairwise(switches))
    assert sel.index == 0
    assert sel.alpha == 1.0


def test_single_order_never_switches() -> None:
    """With one order the index stays 0 while the PE measure is still reported."""
    sel = OrderSelector([0.7], 2, 1e-3, dwell_time=0.0)
    for k in range(100):
        assert sel.update(k * 1e-3, np.ones((1, 3, 2))) == 0
    assert sel.pe.shape == (1,)


def test_reused_w_buffer_changes_nothing():
    """The selector keeps no reference to W: a reused, overwritten buffer gives the same choice."""
    rng = np.random.default_rng(5)
    fresh = OrderSelector([1.0, 0.5], 2, 1e-3, dwell_time=0.0, sample_period=1e-3)
    reused = OrderSelector([1.0, 0.5], 2, 1e-3, dwell_time=0.0, sample_period=1e-3)
    buffer = np.zeros((2, 2, 2))
    for k in range(200):
        W = rng.normal(size=(2, 2, 2)) * np.array([1.0, 1.0 + k / 50])[:, None, None]
        buffer[:] = W
        assert reused.update(k * 1e-3, buffer) == fresh.update(k * 1e-3, W.copy())
        buffer[:] = 1e6
    np.testing.assert_array_equal(reused.Q, fresh.Q)
    np.testing.assert_array_equal(reused.pe, fresh.pe)


def test_residuals_given_only_on_sampled_steps_change_nothing() -> None:
    """samples_next() says when the residual is used: giving it only then is the same selector."""
    rng = np.random.default_rng(2)
    dt = 2e-4
    every = OrderSelector([1.0, 0.7, 0.5], 3, dt, dwell_time=0.01)
    gated = OrderSelector([1.0, 0.7, 0.5], 3, dt, dwell_time=0.01)
    for k in range(3000):
        W = rng.standard_normal((3, 2, 3))
        residual = rng.standard_normal((3, 2)) * (1.0 + np.arange(3))[:, None]
        index = every.update(k * dt, W, residual)
        assert gated.update(k * dt, W, residual if gated.samples_next() else None) == index
    np.testing.assert_array_equal(every.residual, gated.residual)
    np.testing.assert_array_equal(every.score, gated.score)
    np.testing.assert_array_equal(every.Q, gated.Q)
