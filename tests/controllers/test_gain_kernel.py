"""Tests of fracpin.controllers.gain_kernel: the compiled steps equal the numpy ones."""

from __future__ import annotations

import numpy as np
import pytest

from fracpin.controllers import AdaptationGain
from fracpin.controllers.gain_kernel import _cholesky_solve


def _spd(rng: np.random.Generator, n: int) -> np.ndarray:
    a = rng.standard_normal((n, n))
    return a @ a.T + n * np.eye(n)


def _gains(Gamma: np.ndarray, kind: str, integration: str) -> tuple[AdaptationGain, ...]:
    compiled = AdaptationGain(Gamma, kind, 2e-4, integration=integration)
    reference = AdaptationGain(Gamma, kind, 2e-4, integration=integration)
    reference._compiled = False
    return compiled, reference


@pytest.mark.parametrize(
    ("kind", "integration"),
    [("constant", "implicit_euler"), ("constant", "midpoint"),
     ("least_squares", "implicit_euler"), ("least_squares", "midpoint")],
)  # fmt: skip
@pytest.mark.parametrize("diagonal", [False, True])
@pytest.mark.parametrize(("nv", "dim"), [(2, 4), (7, 43)])
def test_compiled_step_equals_numpy_step_over_many_steps(
    kind: str, integration: str, diagonal: bool, nv: int, dim: int
) -> None:
    """Estimates, information matrix and W theta - y agree to 1e-12 relative over 300 steps."""
    rng = np.random.default_rng(3)
    Gamma = np.diag(1.0 + rng.random(dim)) if diagonal else _spd(rng, dim) / dim
    compiled, reference = _gains(Gamma, kind, integration)
    assert compiled._compiled
    theta_c = theta_r = rng.standard_normal(dim)
    W = 30.0 * rng.standard_normal((nv, dim + 1))[:, :dim]  # a strided view, as in the bank
    for _ in range(300):
        W = W + rng.standard_normal(W.shape)
        Yts, y = rng.standard_normal(dim), rng.standard_normal(nv)
        theta_c = compiled.step(theta_c, Yts, W, y)
        theta_r = reference.step(theta_r, Yts, W, y)
        scale = float(np.max(np.abs(theta_r)))
        assert float(np.max(np.abs(theta_c - theta_r))) <= 1e-12 * scale
        if integration == "implicit_euler":  # the midpoint step's residual is not this sample's
            np.testing.assert_allclose(compiled.residual, W @ theta_c - y, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(compiled.P_inv, reference.P_inv, rtol=1e-12)


def test_not_positive_definite_falls_back_on_least_squares_solve() -> None:
    """A singular information matrix takes the numpy path (lstsq), as before, no crash."""
    gain = AdaptationGain(np.eye(3), "least_squares", 1e-2, integration="implicit_euler")
    gain.P_inv = np.zeros((3, 3))  # singular: W'W of rank 1 added below
    W = np.array([[1.0, 0.0, 0.0]])
    theta = gain.step(np.zeros(3), np.ones(3), W, np.zeros(1))
    assert np.all(np.isfinite(theta))
    assert gain.residual.size == 0


def test_returned_estimates_alternate_between_two_buffers() -> None:
    """The compiled step reuses two buffers: the previous estimate survives the next step."""
    rng = np.random.default_rng(4)
    gain = AdaptationGain(np.eye(4), "least_squares", 1e-3, integration="implicit_euler")
    W = rng.standard_normal((2, 4))
    first = gain.step(np.zeros(4), np.ones(4), W, np.ones(2))
    kept = first.copy()
    second = gain.step(first, np.ones(4), W, np.ones(2))
    np.testing.assert_array_equal(first, kept)
    assert not np.shares_memory(first, second)


def _row_cholesky_solve(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The kernel's previous loop order (one row at a time), in Python: the reference bits."""
    n = A.shape[0]
    L = np.zeros((n, n))
    for a in range(n):
        for c in range(a + 1):
            s = A[a, c]
            for k in range(c):
                s -= L[a, k] * L[c, k]
            L[a, c] = np.sqrt(s) if a == c else s / L[c, c]
    x = b.copy()
    for a in range(n):
        s = x[a]
        for k in range(a):
            s -= L[a, k] * x[k]
        x[a] = s / L[a, a]
    for a in range(n - 1, -1, -1):
        s = x[a]
        for k in range(a + 1, n):
            s -= L[k, a] * x[k]
        x[a] = s / L[a, a]
    return L, x


@pytest.mark.parametrize("n", [1, 3, 4, 5, 9, 43])
def test_cholesky_four_rows_at_a_time_gives_the_row_by_row_bits(n: int) -> None:
    """The interleaved factorisation sums every entry in the same order: identical results."""
    rng = np.random.default_rng(n)
    A = _spd(rng, n)
    b = rng.standard_normal(n)
    L_ref, x_ref = _row_cholesky_solve(A, b)
    L, x = np.zeros((n, n)), b.copy()
    assert _cholesky_solve(A, L, x)
    np.testing.assert_array_equal(np.tril(L), L_ref)
    np.testing.assert_array_equal(x, x_ref)


def test_compiled_midpoint_step_keeps_copies_of_reused_buffers() -> None:
    """The previous sample's data are copied: overwriting the caller's buffers changes nothing."""
    rng = np.random.default_rng(5)
    buffered = AdaptationGain(np.eye(4), "least_squares", 1e-3)
    fresh = AdaptationGain(np.eye(4), "least_squares", 1e-3)
    W, y, Yts = np.empty((2, 4)), np.empty(2), np.empty(4)
    theta_b = theta_f = np.zeros(4)
    for _ in range(5):
        W_k, y_k, b_k = rng.standard_normal((2, 4)), rng.standard_normal(2), rng.standard_normal(4)
        W[...], y[...], Yts[...] = W_k, y_k, b_k
        theta_b = buffered.step(theta_b, Yts, W, y).copy()
        theta_f = fresh.step(theta_f, b_k.copy(), W_k.copy(), y_k.copy()).copy()
        W.fill(np.nan)  # the caller reuses its buffers
        y.fill(np.nan)
        Yts.fill(np.nan)
    np.testing.assert_array_equal(theta_b, theta_f)
    assert np.all(np.isfinite(theta_b))


def test_midpoint_not_positive_definite_solves_the_same_averages() -> None:
    """A singular information matrix: the numpy solve on the midpoint data, finite, no crash."""
    gain = AdaptationGain(np.eye(3), "least_squares", 1e-2)
    reference = AdaptationGain(np.eye(3), "least_squares", 1e-2)
    reference._compiled = False
    W = np.array([[1.0, 0.0, 0.0]])
    gain.step(np.zeros(3), np.ones(3), W, np.zeros(1))
    reference.step(np.zeros(3), np.ones(3), W, np.zeros(1))
    gain.P_inv = np.zeros((3, 3))
    reference.P_inv = np.zeros((3, 3))
    theta = gain.step(np.zeros(3), np.ones(3), 2.0 * W, np.ones(1))
    expected = reference.step(np.zeros(3), np.ones(3), 2.0 * W, np.ones(1))
    np.testing.assert_array_equal(theta, expected)
    assert np.all(np.isfinite(theta))


def test_constant_midpoint_step_on_non_finite_data_gives_nan_not_an_exception() -> None:
    """A diverged loop (NaN in W): NaN estimate, which the controller reports, no LinAlgError."""
    gain = AdaptationGain(np.eye(3), "constant", 1e-3)
    W = np.ones((2, 3))
    gain.step(np.zeros(3), np.ones(3), W, np.ones(2))
    theta = gain.step(np.zeros(3), np.ones(3), np.full((2, 3), np.nan), np.ones(2))
    assert np.all(np.isnan(theta))
