"""Tests of fracpin.fractional.bank: several orders in one step."""

import numpy as np
import pytest

from fracpin.errors import DimensionError, NonFiniteError, ParameterError
from fracpin.fractional import FilterBank, FractionalLowPass

DT = 1e-3
ALPHAS = [0.3, 0.65, 1.0]


@pytest.mark.parametrize(
    ("method", "options"),
    [("soe", {}), ("soe", {"hold": "foh"}), ("gl", {}), ("oustaloup", {})],
)
def test_bank_equals_single_filters(method: str, options: dict[str, object]) -> None:
    """Each slice of the bank's output equals the single filter of that order."""
    u = np.random.default_rng(10).normal(size=(200, 7, 5))
    bank = FilterBank(ALPHAS, 120.0, DT, method, **options)
    y = bank.filter(u)
    assert y.shape == (200, len(ALPHAS), 7, 5)
    for i, alpha in enumerate(ALPHAS):
        single = FractionalLowPass(alpha, 120.0, DT, method, **options).filter(u)  # type: ignore[arg-type]
        np.testing.assert_allclose(y[:, i], single, rtol=1e-13, atol=1e-13)


def test_step_output_shape_and_filter_equals_stepping() -> None:
    """step() returns (n_orders, *u.shape) and filter() equals stepping."""
    u = np.random.default_rng(11).normal(size=(30, 4))
    a = FilterBank(ALPHAS, 120.0, DT)
    b = FilterBank(ALPHAS, 120.0, DT)
    stepped = np.stack([a.step(row) for row in u])
    assert stepped.shape == (30, 3, 4)
    np.testing.assert_array_equal(b.filter(u), stepped)


def test_reset_and_scalar_order() -> None:
    """reset() restarts from rest; a scalar alpha gives a bank of one order."""
    u = np.random.default_rng(12).normal(size=(40, 2))
    bank = FilterBank(0.5, 120.0, DT)
    first = bank.filter(u)
    bank.reset()
    np.testing.assert_array_equal(bank.filter(u), first)
    assert first.shape == (40, 1, 2)
    assert bank.n_orders == 1


def test_bank_rejects_bad_input_and_keeps_state() -> None:
    """Shape changes, NaN input and bad orders raise FracpinErrors; a NaN never enters the state."""
    rng = np.random.default_rng(13)
    u = rng.normal(size=(20, 3))
    bank = FilterBank(ALPHAS, 120.0, DT, shape=(3,))
    ref = FilterBank(ALPHAS, 120.0, DT)
    bank.filter(u[:10])
    ref.filter(u[:10])
    with pytest.raises(DimensionError):
        bank.step(np.zeros(4))
    with pytest.raises(NonFiniteError):
        bank.step(np.array([0.0, np.nan, 1.0]))
    with pytest.raises(NonFiniteError):
        bank.filter(np.full((2, 3), np.inf))
    np.testing.assert_array_equal(bank.filter(u[10:]), ref.filter(u[10:]))
    for bad in ([], [0.5, 1.2], [0.0]):
        with pytest.raises(ParameterError, match="alphas"):
            FilterBank(bad, 120.0, DT)


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_reused_input_buffer_changes_nothing(hold):
    """Filters keep copies of what they need (foh: the previous input), not the caller's array."""
    rng = np.random.default_rng(2)
    fresh = FilterBank([1.0, 0.6], 20.0, 1e-3, hold=hold)
    reused = FilterBank([1.0, 0.6], 20.0, 1e-3, hold=hold)
    single = FractionalLowPass(0.6, 20.0, 1e-3, hold=hold)
    single_fresh = FractionalLowPass(0.6, 20.0, 1e-3, hold=hold)
    buffer = np.zeros(3)
    for _ in range(100):
        u = rng.normal(size=3)
        buffer[:] = u
        np.testing.assert_array_equal(reused.step(buffer), fresh.step(u.copy()))
        np.testing.assert_array_equal(single.step(buffer), single_fresh.step(u.copy()))
        buffer[:] = 1e9
