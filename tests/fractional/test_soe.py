"""Tests of fracpin.fractional.soe: the sum-of-exponentials design."""

import numpy as np
import pytest

from fracpin.errors import FilterDesignError
from fracpin.fractional import FractionalLowPass, design_soe, step_response
from fracpin.fractional.soe import reference_step


@pytest.mark.parametrize("hold", ["zoh", "foh"])
@pytest.mark.parametrize("lam", [1.0, 120.0, 1000.0])
@pytest.mark.parametrize("alpha", [0.2, 0.5, 0.9, 0.99])
def test_poles_in_unit_interval_and_weights_positive(alpha: float, lam: float, hold: str) -> None:
    """Every design has real poles in (0, 1) and positive weights and direct terms."""
    d = design_soe(alpha, lam * 1e-3**alpha, hold=hold)
    assert np.all((d.poles > 0.0) & (d.poles < 1.0))
    assert np.all(d.weights > 0.0)
    assert d.direct >= 0.0
    assert d.direct_prev >= 0.0
    assert d.error <= d.tol


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_first_order_is_exact_with_one_mode(hold: str) -> None:
    """Order 1 is the lag lam/(s + lam): one mode, exact to rounding."""
    mu = 0.12
    d = design_soe(1.0, mu, hold=hold)
    assert d.n_modes == 1
    k = np.arange(2000.0)
    np.testing.assert_allclose(d.step_response(k), reference_step(1.0, mu, k, hold), atol=1e-14)
    if hold == "zoh":
        np.testing.assert_allclose(d.step_response(k), -np.expm1(-mu * (k + 1)), atol=1e-14)


def test_design_depends_on_alpha_and_lam_dt_alpha_only() -> None:
    """Two (lam, dt) pairs with the same lam*dt^alpha share one cached design."""
    alpha = 0.6
    a = FractionalLowPass(alpha, 120.0, 1e-3, horizon=100.0)
    lam2 = 120.0 * (1e-3 / 2e-4) ** alpha
    b = FractionalLowPass(alpha, lam2, 2e-4, horizon=20.0)
    assert a.design.mu == pytest.approx(b.design.mu, rel=1e-12)
    np.testing.assert_allclose(a.poles, b.poles, rtol=1e-9)
    # and the filters' responses agree at the same instants
    ya = a.filter(np.ones(10))
    yb = b.filter(np.ones(50))[4::5]
    assert np.max(np.abs(ya - step_response(alpha, 120.0, 1e-3 * np.arange(1, 11)))) < 1e-7
    assert np.max(np.abs(yb - step_response(alpha, lam2, 2e-4 * np.arange(5, 51, 5)))) < 1e-7


def test_design_is_cached() -> None:
    """The same arguments return the same design object."""
    assert design_soe(0.45, 0.5) is design_soe(0.45, 0.5)


def test_tighter_tolerance_needs_more_modes_and_is_met() -> None:
    """Lowering tol adds modes, and the checked error stays below each tol."""
    counts = []
    for tol in (1e-6, 1e-8, 1e-10):
        d = design_soe(0.5, 120.0 * 1e-3**0.5, tol=tol)
        counts.append(d.n_modes)
        k = np.arange(10_000.0)
        err = np.max(np.abs(d.step_response(k) - reference_step(0.5, d.mu, k, "zoh")))
        assert err <= tol
    assert counts == sorted(counts)
    assert counts[0] < counts[-1]


def test_hankel_estimate_bounds_the_error() -> None:
    """Twice the discarded Hankel singular values over the horizon bound the error (within 20x)."""
    d = design_soe(0.7, 120.0 * 1e-3**0.7)
    assert d.error <= d.error_estimate
    assert d.error_estimate <= 20.0 * max(d.error, 1e-12)


def test_unreachable_tolerance_names_the_value() -> None:
    """A tolerance below the quadrature floor raises FilterDesignError with tol and best error."""
    with pytest.raises(FilterDesignError, match="tol=1e-15") as info:
        design_soe(0.3, 1.0, tol=1e-15, max_modes=10)
    assert info.value.name == "tol"
    assert info.value.best_error > 1e-15


def test_longer_horizon_keeps_accuracy() -> None:
    """A 1e6-sample horizon still meets tol at the far end, with at most 32 modes."""
    d = design_soe(0.5, 120.0 * 1e-3**0.5, horizon=1_000_000)
    k = np.array([0.0, 10.0, 1e3, 1e5, 999_999.0])
    err = np.abs(d.step_response(k) - reference_step(0.5, d.mu, k, "zoh"))
    assert np.all(err <= d.tol)
    assert d.n_modes <= 32


def test_cached_design_is_read_only() -> None:
    """A shared (cached) design cannot be changed through its arrays."""
    d = design_soe(0.45, 0.5)
    with pytest.raises(ValueError, match="read-only"):
        d.poles[0] = 0.5
