"""Tests of fracpin.fractional.lowpass: the single online filter."""

import numpy as np
import pytest

from fracpin.errors import (
    DimensionError,
    FilterDesignError,
    FracpinError,
    NonFiniteError,
    ParameterError,
)
from fracpin.fractional import FractionalLowPass, held_derivative, step_response
from fracpin.fractional.reference import sampled_frequency_response
from fracpin.fractional.soe import reference_step

DT = 1e-3
N_STEPS = 10_000


@pytest.mark.parametrize("lam", [1.0, 120.0, 1000.0])
@pytest.mark.parametrize("alpha", [0.2, 0.35, 0.5, 0.7, 0.9, 0.99, 1.0])
def test_step_response_within_1e_7(alpha: float, lam: float) -> None:
    """SOE with default tol stays within 1e-7 of 1 - E_alpha(-lam t^alpha) at every sample."""
    f = FractionalLowPass(alpha, lam, DT)
    y = f.filter(np.ones(N_STEPS))
    exact = step_response(alpha, lam, DT * np.arange(1, N_STEPS + 1))
    assert f.n_modes <= 32
    assert np.max(np.abs(y - exact)) <= 1e-7
    assert np.all(np.diff(y) >= -4 * np.finfo(float).eps)  # monotone up to rounding


@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_filter_equals_stepping(hold: str) -> None:
    """filter(u_seq) returns exactly what step() returns sample by sample."""
    u = np.random.default_rng(0).normal(size=(300, 3, 4))
    a = FractionalLowPass(0.6, 120.0, DT, hold=hold)
    b = FractionalLowPass(0.6, 120.0, DT, hold=hold)
    stepped = np.stack([a.step(row) for row in u])
    np.testing.assert_array_equal(b.filter(u), stepped)


def test_reset_restarts_from_rest() -> None:
    """After reset() the filter repeats its response from rest."""
    u = np.random.default_rng(1).normal(size=(200, 5))
    f = FractionalLowPass(0.5, 120.0, DT)
    first = f.filter(u)
    f.reset()
    np.testing.assert_array_equal(f.filter(u), first)


def test_shape_change_rejected() -> None:
    """An input whose shape differs from the first one raises DimensionError naming both shapes."""
    f = FractionalLowPass(0.5, 120.0, DT)
    f.step(np.zeros(3))
    with pytest.raises(DimensionError, match=r"\(3,\).*\(4,\)"):
        f.step(np.zeros(4))


@pytest.mark.parametrize("method", ["soe", "gl", "oustaloup"])
def test_nan_never_enters_state(method: str) -> None:
    """NaN or inf input raises NonFiniteError and leaves the state untouched."""
    rng = np.random.default_rng(2)
    u = rng.normal(size=(50, 4))
    f = FractionalLowPass(0.5, 120.0, DT, method)
    g = FractionalLowPass(0.5, 120.0, DT, method)
    f.filter(u[:25])
    g.filter(u[:25])
    for bad in (np.nan, np.inf, -np.inf):
        x = u[25].copy()
        x[2] = bad
        with pytest.raises(NonFiniteError, match="u"):
            f.step(x)
    np.testing.assert_array_equal(f.filter(u[25:]), g.filter(u[25:]))


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"alpha": 0.0}, "alpha"),
        ({"alpha": 1.5}, "alpha"),
        ({"alpha": float("nan")}, "alpha"),
        ({"lam": 0.0}, "lam"),
        ({"lam": -1.0}, "lam"),
        ({"dt": 0.0}, "dt"),
        ({"dt": -1e-3}, "dt"),
        ({"method": "euler"}, "method"),
        ({"hold": "cubic"}, "hold"),
    ],
)
def test_bad_parameters_named(kwargs: dict[str, object], name: str) -> None:
    """Out-of-range alpha, lam, dt, method or hold raise ParameterError naming the argument."""
    args: dict[str, object] = {"alpha": 0.5, "lam": 120.0, "dt": DT, **kwargs}
    with pytest.raises(ParameterError, match=name) as info:
        FractionalLowPass(**args)  # type: ignore[arg-type]
    assert info.value.name == name
    assert isinstance(info.value, FracpinError)


def test_held_derivative_is_exact_for_piecewise_linear_input() -> None:
    """Filtering (p_k+1 - p_k)/dt equals the exact filtered derivative of a ramp: H[1] step."""
    f = FractionalLowPass(0.7, 120.0, DT)
    t = DT * np.arange(101)
    p = 3.0 * t  # a ramp: dp/dt = 3 exactly
    y = np.array([f.step(held_derivative(p[k], p[k + 1], DT)) for k in range(100)])
    np.testing.assert_allclose(y, 3.0 * step_response(0.7, 120.0, t[1:]), atol=1e-7)


def test_step_response_is_monotone_and_bounded() -> None:
    """The SOE step response never decreases and stays below 1 (positive weights, DC gain 1)."""
    for alpha in (0.2, 0.5, 0.9):
        y = FractionalLowPass(alpha, 120.0, DT).filter(np.ones(5000))
        assert np.all(np.diff(y) >= -4 * np.finfo(float).eps)  # monotone up to rounding
        assert y[-1] < 1.0 + 1e-8


@pytest.mark.parametrize("alpha", [0.7, 0.9])
@pytest.mark.parametrize("hold", ["zoh", "foh"])
def test_sinusoid_steady_state_matches_exact_gain(alpha: float, hold: str) -> None:
    """After the transient, a sampled sinusoid is scaled and shifted as the exact sampled H says.

    Frequencies: below, at and above the corner lam^(1/alpha). The reference is
    H's response to the held input (quadrature of its Stieltjes integral).
    """
    lam = 120.0
    w = np.array([0.25, 1.0, 4.0]) * lam ** (1.0 / alpha)
    w = np.minimum(w, 2500.0)
    theta = w * DT
    n = np.arange(20_000)
    u = np.concatenate([np.cos(np.outer(n, theta)), np.sin(np.outer(n, theta))], axis=1)
    y = FractionalLowPass(alpha, lam, DT, hold=hold).filter(u)
    gain = (y[-1, :3] + 1j * y[-1, 3:]) * np.exp(-1j * theta * n[-1])
    exact = sampled_frequency_response(alpha, lam, w, DT, hold)
    np.testing.assert_allclose(np.abs(gain), np.abs(exact), rtol=0, atol=1e-6)
    np.testing.assert_allclose(np.angle(gain), np.angle(exact), rtol=0, atol=1e-6)


def test_foh_step_ramps_over_first_period() -> None:
    """With FOH the input starts from zero: the response is that to a ramp over the first period."""
    alpha, lam = 0.6, 120.0
    mu = lam * DT**alpha
    y = FractionalLowPass(alpha, lam, DT, hold="foh").filter(np.ones(3000))
    exact = reference_step(alpha, mu, np.arange(3000.0), "foh")
    np.testing.assert_allclose(y, exact, rtol=0, atol=1e-7)


def test_held_derivative_identity_for_piecewise_linear_signal() -> None:
    """H[(p_k+1 - p_k)/dt] is the exact response to the slopes of a random piecewise-linear p."""
    alpha, lam, n = 0.5, 120.0, 60
    p = np.cumsum(np.random.default_rng(3).normal(size=n + 1))
    f = FractionalLowPass(alpha, lam, DT)
    y = np.array([f.step(held_derivative(p[k], p[k + 1], DT)) for k in range(n)])
    slopes = np.diff(p) / DT
    t = DT * np.arange(n + 1)
    s = step_response(alpha, lam, t)
    # y(t_m) = sum_k slope_k (s(t_m - t_k) - s(t_m - t_k+1)), for k < m
    exact = np.array(
        [sum(slopes[k] * (s[m - k] - s[m - k - 1]) for k in range(m)) for m in range(1, n + 1)]
    )
    np.testing.assert_allclose(y, exact, rtol=1e-7, atol=1e-7 * np.max(np.abs(exact)))


def test_any_input_shape() -> None:
    """Scalars, vectors and matrices are filtered elementwise, shape preserved."""
    rng = np.random.default_rng(4)
    for shape in [(), (3,), (7, 43)]:
        u = rng.normal(size=(20, *shape))
        f = FractionalLowPass(0.5, 120.0, DT, shape=shape)
        y = f.filter(u)
        assert y.shape == u.shape
        flat = FractionalLowPass(0.5, 120.0, DT).filter(u.reshape(20, -1))
        np.testing.assert_allclose(y.reshape(20, -1), flat, rtol=1e-15, atol=1e-15)


def test_shape_given_at_construction_is_enforced() -> None:
    """shape= fixes the input shape before the first call."""
    f = FractionalLowPass(0.5, 120.0, DT, shape=(2, 3))
    with pytest.raises(DimensionError):
        f.step(np.zeros(6))


def test_unreachable_tolerance_raises_filter_design_error() -> None:
    """A tolerance the allowed modes cannot reach raises FilterDesignError naming tol."""
    with pytest.raises(FilterDesignError, match="tol=1e-14") as info:
        FractionalLowPass(0.5, 120.0, DT, tol=1e-14, max_modes=8)
    assert info.value.value == 1e-14


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"tol": -1.0}, "tol"),
        ({"max_modes": 0}, "max_modes"),
        ({"horizon": 0.0}, "horizon"),
        ({"method": "gl", "memory": 0}, "memory"),
        ({"method": "oustaloup", "n_pairs": 0}, "n_pairs"),
        ({"method": "oustaloup", "band": (10.0, 1.0)}, "band"),
    ],
)
def test_bad_method_options_named(kwargs: dict[str, object], name: str) -> None:
    """Bad method options raise ParameterError naming the option."""
    with pytest.raises(ParameterError, match=name):
        FractionalLowPass(0.5, 120.0, DT, **kwargs)  # type: ignore[arg-type]


def test_design_attributes_exposed() -> None:
    """poles, weights, direct and n_modes describe the realisation actually run."""
    f = FractionalLowPass(0.5, 120.0, DT)
    assert f.n_modes == f.poles.size == f.weights.size == f.design.n_modes
    k = np.arange(50)
    y = f.filter(np.ones(50))
    np.testing.assert_allclose(y, f.design.step_response(k), rtol=1e-13)
    assert f.direct == f.design.direct


@pytest.mark.parametrize("bad", ["abc", np.array([1.0 + 2.0j]), [[1.0], [2.0, 3.0]]])
def test_non_numeric_or_complex_input_rejected(bad: object) -> None:
    """Text, complex or ragged input raises ParameterError naming u, before touching the state."""
    f = FractionalLowPass(0.5, 120.0, DT)
    with pytest.raises(ParameterError, match="u"):
        f.step(bad)  # type: ignore[arg-type]
    assert f.shape is None


def test_bad_shape_rejected() -> None:
    """A negative or fractional shape raises ParameterError naming shape."""
    for shape in [(-1,), (2.5,)]:
        with pytest.raises(ParameterError, match="shape"):
            FractionalLowPass(0.5, 120.0, DT, shape=shape)  # type: ignore[arg-type]


def test_absurd_lam_rejected() -> None:
    """A lam with its corner far beyond the sample rate (lam dt^alpha > 1e12) raises, naming lam."""
    with pytest.raises(ParameterError, match="lam") as info:
        FractionalLowPass(0.5, 1e300, DT)
    assert info.value.name == "lam"
    assert FractionalLowPass(0.5, 1e12, DT).filter(np.ones(3)) == pytest.approx(1.0, abs=1e-9)
