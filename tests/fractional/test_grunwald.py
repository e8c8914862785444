"""Tests of fracpin.fractional.grunwald: the Grünwald–Letnikov baseline."""

import numpy as np
import pytest

from fracpin.fractional import FractionalLowPass, step_response
from fracpin.fractional.grunwald import gl_coefficients


def test_coefficients_are_binomials() -> None:
    """GL weights are (-1)^j binom(alpha, j); alpha = 1 gives [1, -1, 0, ...]."""
    a = 0.4
    w = gl_coefficients(a, 3)
    np.testing.assert_allclose(w, [1.0, -a, a * (a - 1) / 2, -a * (a - 1) * (a - 2) / 6])
    np.testing.assert_allclose(gl_coefficients(1.0, 4), [1.0, -1.0, 0.0, 0.0, 0.0])


def test_alpha_one_is_backward_euler() -> None:
    """For alpha = 1, GL is the implicit Euler step y_n = (y_n-1 + mu u_n)/(1 + mu)."""
    mu = 120.0 * 1e-3
    y = FractionalLowPass(1.0, 120.0, 1e-3, method="gl").filter(np.ones(50))
    expected = 1.0 - (1.0 + mu) ** -np.arange(1.0, 51.0)
    np.testing.assert_allclose(y, expected, rtol=1e-12)


@pytest.mark.parametrize("alpha", [0.3, 0.7])
def test_converges_as_dt_shrinks(alpha: float) -> None:
    """The step-response error at t = 0.05 s falls by about 10x when dt falls by 10x."""
    t_end, errors = 0.05, []
    for dt in (1e-3, 1e-4):
        n = round(t_end / dt)
        y = FractionalLowPass(alpha, 120.0, dt, method="gl").filter(np.ones(n))
        exact = step_response(alpha, 120.0, dt * np.arange(1, n + 1))
        errors.append(np.max(np.abs(y - exact)[n // 2 :]))
    assert errors[1] < 0.3 * errors[0]


def test_short_memory_matches_full_until_memory_fills() -> None:
    """Memory L equals full memory for the first L + 1 samples, then drifts a little."""
    u = np.random.default_rng(20).normal(size=(300, 3))
    full = FractionalLowPass(0.5, 120.0, 1e-3, method="gl").filter(u)
    short_filter = FractionalLowPass(0.5, 120.0, 1e-3, method="gl", memory=100)
    short = short_filter.filter(u)
    np.testing.assert_allclose(short[:101], full[:101], rtol=1e-13, atol=1e-14)
    assert 0.0 < np.max(np.abs(short - full)) < 0.1
    assert short_filter.n_modes == 100


def test_full_memory_grows_with_steps() -> None:
    """Full-memory GL holds every past sample (its cost grows with time)."""
    f = FractionalLowPass(0.5, 120.0, 1e-3, method="gl")
    f.filter(np.ones((2500, 2)))
    assert f.n_modes == 2500
    f.reset()
    assert f.n_modes == 0
