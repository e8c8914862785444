"""Tests of fracpin.fractional.oustaloup: Oustaloup's approximation closed into the low-pass."""

import numpy as np
import pytest
import scipy.signal

from fracpin.fractional import FractionalLowPass, step_response
from fracpin.fractional.oustaloup import close_loop, oustaloup_state_space, oustaloup_zpk


def _freq(system, w):  # type: ignore[no-untyped-def]
    s = 1j * w
    n = system.A.shape[0]
    return np.array(
        [system.C @ np.linalg.solve(si * np.eye(n) - system.A, system.B) + system.D for si in s]
    )


@pytest.mark.parametrize(("refined", "rtol"), [(False, 0.01), (True, 0.06)])
def test_fits_s_alpha_inside_the_band(refined: bool, rtol: float) -> None:
    """|O(jw)| is close to w^alpha and its phase within 1 deg of alpha*90 deg mid-band.

    The refined variant (as FOMCON computes it) is (d/b)^alpha ~ 5% low there.
    """
    alpha = 0.5
    system = oustaloup_state_space(alpha, (1e-3, 1e3), 5, refined)
    w = np.logspace(-1, 1, 9)
    o = _freq(system, w)
    np.testing.assert_allclose(np.abs(o), w**alpha, rtol=rtol)
    np.testing.assert_allclose(np.degrees(np.angle(o)), 45.0, atol=1.0)


def test_state_space_matches_zero_pole_gain() -> None:
    """The cascade realisation has the zeros, poles and gain of Oustaloup's formula."""
    zeros, poles, gain = oustaloup_zpk(0.3, (1e-2, 1e2), 3)
    system = oustaloup_state_space(0.3, (1e-2, 1e2), 3)
    w = np.array([0.1, 1.0, 30.0])
    _, expected = scipy.signal.freqs_zpk(-zeros, -poles, gain, w)
    np.testing.assert_allclose(_freq(system, w), expected, rtol=1e-10)


def test_closed_loop_is_lam_over_o_plus_lam() -> None:
    """close_loop(O, lam) realises lam/(O + lam)."""
    system = oustaloup_state_space(0.6, (1e-3, 1e3), 4)
    closed = close_loop(system, 120.0)
    w = np.array([0.5, 20.0, 500.0])
    o = _freq(system, w)
    np.testing.assert_allclose(_freq(closed, w), 120.0 / (o + 120.0), rtol=1e-10)


@pytest.mark.parametrize("alpha", [0.5, 0.9])
def test_converges_as_n_and_band_grow(alpha: float) -> None:
    """The step-response error over 2 s falls as N and the band grow (from FOMCON's default)."""
    n_steps, dt, errors = 2000, 1e-3, []
    exact = step_response(alpha, 120.0, dt * np.arange(1, n_steps + 1))
    for n_pairs, band in [(5, (1e-3, 1e3)), (8, (1e-4, 1e4)), (12, (1e-5, 1e5))]:
        f = FractionalLowPass(alpha, 120.0, dt, "oustaloup", n_pairs=n_pairs, band=band)
        errors.append(np.max(np.abs(f.filter(np.ones(n_steps)) - exact)))
    assert errors[0] > 1e-3
    assert errors[1] < 0.5 * errors[0]
    assert errors[2] < 0.5 * errors[1]


def test_filter_is_exact_discretisation() -> None:
    """The discretised closed loop equals scipy's ZOH discretisation step by step."""
    alpha, dt = 0.4, 1e-3
    f = FractionalLowPass(alpha, 120.0, dt, "oustaloup", n_pairs=3)
    closed = close_loop(oustaloup_state_space(alpha, (1e-3, 1e3), 3), 120.0)
    u = np.random.default_rng(30).normal(size=200)
    F, G, C, D, _ = scipy.signal.cont2discrete(
        (closed.A, closed.B[:, None], closed.C[None, :], np.array([[closed.D]])), dt, "zoh"
    )
    x = np.zeros(F.shape[0])
    expected = []
    for uk in u:
        x = F @ x + G[:, 0] * uk
        expected.append(C[0] @ x + D[0, 0] * uk)  # output at the end of the held period
    np.testing.assert_allclose(f.filter(u), expected, rtol=1e-9, atol=1e-12)
