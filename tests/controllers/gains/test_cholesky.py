"""Tests of fracpin.controllers.gains.cholesky: the gain laws' dense kernels."""

from __future__ import annotations

import numpy as np
import pytest

from fracpin.controllers.gains.cholesky import (
    average_with_previous,
    cholesky_solve,
    inverse_trace,
    keep_sample,
    residual,
    sample_views,
)


def _spd(rng: np.random.Generator, n: int) -> np.ndarray:
    a = rng.standard_normal((n, n))
    return a @ a.T + n * np.eye(n)


def _row_cholesky_solve(A: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One row at a time, in Python: the reference bits."""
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
    """The right-looking factorisation takes every entry's terms in the same order: same bits."""
    rng = np.random.default_rng(n)
    A = _spd(rng, n)
    b = rng.standard_normal(n)
    L_ref, x_ref = _row_cholesky_solve(A, b)
    U, x = np.zeros((n, n)), b.copy()
    assert cholesky_solve(A, U, x)
    np.testing.assert_array_equal(np.triu(U), L_ref.T)
    np.testing.assert_array_equal(x, x_ref)
    assert not cholesky_solve(-A, U, x.copy())


@pytest.mark.parametrize("n", [1, 4, 43])
def test_inverse_trace_is_the_trace_of_the_inverse(n: int) -> None:
    """tr(A^-1) from A's factor equals numpy's trace of the inverse."""
    rng = np.random.default_rng(n)
    A = _spd(rng, n)
    U = np.ascontiguousarray(np.linalg.cholesky(A).T)
    trace = inverse_trace(U, np.zeros((n, n)))
    assert trace == pytest.approx(np.trace(np.linalg.inv(A)), rel=1e-12)


def test_residual_and_midpoint_averages() -> None:
    """E = W theta - y; the averages with the previous sample, which is then replaced."""
    rng = np.random.default_rng(2)
    W0, W1 = rng.standard_normal((2, 3, 5))
    y0, y1 = rng.standard_normal((2, 3))
    b0, b1 = rng.standard_normal((2, 5))
    theta = rng.standard_normal(5)
    e = np.zeros(3)
    residual(W1, theta, y1, e)
    np.testing.assert_allclose(e, W1 @ theta - y1, rtol=1e-14)
    midpoint = np.zeros((2, 5, 5))
    keep_sample(midpoint, W0, y0, b0)
    W_mid, y_mid, b_mid = average_with_previous(midpoint, W1, y1, b1)
    np.testing.assert_array_equal(W_mid, 0.5 * (W0 + W1))
    np.testing.assert_array_equal(y_mid, 0.5 * (y0 + y1))
    np.testing.assert_array_equal(b_mid, 0.5 * (b0 + b1))
    assert W_mid.flags.c_contiguous  # the gain laws' loops on it vectorise
    W_kept, y_kept, b_kept = sample_views(midpoint[0], 3, 5)
    np.testing.assert_array_equal(W_kept, W1)
    np.testing.assert_array_equal(y_kept, y1)
    np.testing.assert_array_equal(b_kept, b1)
    W_same, _, _ = sample_views(midpoint[1], 3, 5)
    assert np.shares_memory(W_same, midpoint[1])
    np.testing.assert_array_equal(W_same, W_mid)
