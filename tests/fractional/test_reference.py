"""Tests of fracpin.fractional.reference: exact responses of lam/(s^alpha + lam)."""

import numpy as np
import pytest
import scipy.integrate
import scipy.special

from fracpin.errors import NonFiniteError, ParameterError
from fracpin.fractional import frequency_response, impulse_response, step_response
from fracpin.fractional.reference import (
    dc_tail,
    mittag_leffler,
    sampled_frequency_response,
    stieltjes_density,
)


def test_first_order_closed_forms() -> None:
    """For alpha = 1: step 1 - exp(-lam t), impulse lam exp(-lam t), H = lam/(jw + lam)."""
    t = np.linspace(0.0, 0.1, 50)
    np.testing.assert_allclose(step_response(1.0, 120.0, t), -np.expm1(-120.0 * t), atol=1e-14)
    np.testing.assert_allclose(
        impulse_response(1.0, 120.0, t), 120.0 * np.exp(-120.0 * t), rtol=1e-13
    )
    w = np.array([-3.0, 0.5, 120.0, 1e4])
    np.testing.assert_allclose(frequency_response(1.0, 120.0, w), 120.0 / (1j * w + 120.0))


def test_known_mittag_leffler_values() -> None:
    """E_1/2(-x) = exp(x^2) erfc(x) and E_0.5(-12) = 0.0469 (where power series fail)."""
    x = np.array([0.5, 2.0, 12.0])
    erfcx = scipy.special.erfcx(x)
    np.testing.assert_allclose(mittag_leffler(-x, 0.5, 1.0), erfcx, rtol=1e-12)
    assert mittag_leffler(np.array(-12.0), 0.5) == pytest.approx(0.046854221, rel=1e-7)


@pytest.mark.parametrize("alpha", [0.3, 0.8])
def test_impulse_is_derivative_of_step(alpha: float) -> None:
    """impulse_response = d/dt step_response (central differences)."""
    t = np.linspace(0.01, 0.5, 20)
    h = 1e-6
    numeric = (step_response(alpha, 50.0, t + h) - step_response(alpha, 50.0, t - h)) / (2 * h)
    np.testing.assert_allclose(impulse_response(alpha, 50.0, t), numeric, rtol=1e-6)


@pytest.mark.parametrize("alpha", [0.25, 0.6, 0.95])
def test_stieltjes_density_represents_h(alpha: float) -> None:
    """The integral of K(r)/(s + r) equals lam/(s^alpha + lam) at real s, and dc_tail(0) = 1."""
    lam = 3.0
    for s in (0.1, 2.0, 50.0):
        value, _ = scipy.integrate.quad(
            lambda x, s=s: np.exp(x) * stieltjes_density(alpha, lam, np.exp(x)) / (s + np.exp(x)),
            -80.0,
            (30.0 + np.log(lam)) / alpha,
            points=[np.log(lam) / alpha],
            limit=400,
        )
        assert value == pytest.approx(lam / (s**alpha + lam), rel=1e-8)
    assert dc_tail(alpha, lam, 0.0) == pytest.approx(1.0, rel=1e-14)


@pytest.mark.parametrize("alpha", [0.5, 0.9])
def test_sampled_response_tends_to_h(alpha: float) -> None:
    """As dt -> 0 the exact FOH gain tends to H(jw), and the ZOH gain to H(jw) e^(jw dt/2)."""
    w = np.array([10.0, 150.0])
    exact = frequency_response(alpha, 120.0, w)
    errors = []
    for dt in (1e-3, 1e-4, 1e-5):
        foh = sampled_frequency_response(alpha, 120.0, w, dt, "foh")
        zoh = sampled_frequency_response(alpha, 120.0, w, dt, "zoh") * np.exp(-0.5j * w * dt)
        errors.append((np.max(np.abs(foh - exact)), np.max(np.abs(zoh - exact))))
    errors_arr = np.array(errors)
    assert np.all(errors_arr[1:] < 0.2 * errors_arr[:-1])
    assert errors_arr[-1, 0] < 1e-6
    assert errors_arr[-1, 1] < 1e-3


def test_frequency_response_is_conjugate_symmetric_and_unit_dc() -> None:
    """H(-jw) = conj H(jw), H(0) = 1 and |H| decreases with w."""
    w = np.logspace(-2, 4, 30)
    h = frequency_response(0.4, 120.0, w)
    np.testing.assert_allclose(frequency_response(0.4, 120.0, -w), np.conj(h))
    assert frequency_response(0.4, 120.0, 0.0) == pytest.approx(1.0)
    assert np.all(np.diff(np.abs(h)) < 0.0)


def test_bad_arguments_named() -> None:
    """Negative or non-finite times and bad orders raise FracpinErrors naming the argument."""
    with pytest.raises(ParameterError, match="t must be >= 0"):
        step_response(0.5, 1.0, [-1.0])
    with pytest.raises(NonFiniteError):
        impulse_response(0.5, 1.0, [np.nan])
    with pytest.raises(ParameterError, match="alpha"):
        step_response(1.5, 1.0, [1.0])
    with pytest.raises(ParameterError, match="lam"):
        frequency_response(0.5, -1.0, [1.0])
    with pytest.raises(ParameterError, match="w"):
        sampled_frequency_response(0.5, 1.0, [4000.0], 1e-3)
