"""Tests of fracpin.fractional.quadrature: the Stieltjes modes of mu/(s^alpha + mu)."""

import numpy as np
import pytest

from fracpin.fractional.quadrature import FAST_RATE, rate_floor, stieltjes_modes
from fracpin.fractional.reference import dc_tail, stieltjes_density


@pytest.mark.parametrize("alpha", [0.2, 0.5, 0.9, 0.99])
@pytest.mark.parametrize("mu", [0.01, 0.38, 25.0])
def test_modes_reproduce_h_at_real_s(alpha: float, mu: float) -> None:
    """The modes reproduce mu/(s^alpha + mu) at real s to 1e-9.

    Fast part: c/(s + r) = c/r - s c/(r (s + r)), with sum c/r the closed-form gain.
    """
    r, c, rf, cf, fast_gain = stieltjes_modes(alpha, mu, 1e-8, 100_000)
    assert np.all(c > 0.0)
    assert np.all(cf > 0.0)
    assert r.max() <= FAST_RATE <= rf.min()
    for s in (1e-3, 0.3, 5.0):
        value = np.sum(c / (s + r)) + fast_gain - s * np.sum(cf / (rf * (s + rf)))
        assert value == pytest.approx(mu / (s**alpha + mu), abs=1e-9)
    # the DC gain is that of the rates above the floor (closed form)
    floor = rate_floor(alpha, mu, 1e-8, 100_000)
    assert np.sum(c / r) + fast_gain == pytest.approx(dc_tail(alpha, mu, floor), abs=1e-9)


def test_dropped_slow_modes_are_negligible_over_the_horizon() -> None:
    """Modes below the rate floor move the step response by < tol/100 over the horizon."""
    alpha, mu, tol, horizon = 0.2, 0.25, 1e-8, 100_000
    floor = rate_floor(alpha, mu, tol, horizon)
    x = np.linspace(np.log(floor) - 60.0, np.log(floor), 20_001)
    r = np.exp(x)
    dropped = horizon * np.trapezoid(r * stieltjes_density(alpha, mu, r), x)
    assert dropped < 1e-2 * tol
    assert floor < 1.0 / horizon
