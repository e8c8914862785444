"""Tests of fracpin.controllers.log_det_potential (metric, gradient and divergence of psi)."""

from __future__ import annotations

import numpy as np
import pytest

from _pseudo_inertia_samples import consistent_parameters
from fracpin.controllers.log_det_potential import LogDetPotential
from fracpin.errors import ParameterError
from fracpin.regressors.pseudo_inertia import pseudo_inertia


def _psi(gain: LogDetPotential, theta: np.ndarray) -> float:
    """The potential, written independently: -sum log det J_i / gamma_i + Euclidean extras."""
    n = 10 * gain.nbodies
    weights = 1.0 / gain.gamma_bodies
    value = sum(
        -w * np.linalg.slogdet(pseudo_inertia(theta[10 * i : 10 * i + 10]))[1]
        for i, w in enumerate(weights)
    )
    extras = theta[n:]
    return float(value + 0.5 * extras @ (extras / np.diag(gain.Gamma)[n:]))


def _gain(nbodies: int = 2, extras: int = 2, **kwargs) -> LogDetPotential:
    rng = np.random.default_rng(7)
    diagonal = np.concatenate([np.repeat(rng.uniform(0.5, 2.0, nbodies), 10), np.ones(extras)])
    return LogDetPotential(np.diag(diagonal), nbodies, **kwargs)


def test_gradient_and_hessian_match_finite_differences() -> None:
    """The gradient and Hessian of psi equal central differences of psi and of the gradient."""
    rng = np.random.default_rng(0)
    gain = _gain()
    theta = np.concatenate([consistent_parameters(rng, 2), [0.3, 0.7]])
    h = 1e-6
    eye = np.eye(theta.size)
    fd_grad = np.array(
        [(_psi(gain, theta + h * e) - _psi(gain, theta - h * e)) / (2 * h) for e in eye]
    )
    np.testing.assert_allclose(gain.gradient(theta), fd_grad, rtol=1e-6, atol=1e-6)
    fd_hess = np.stack(
        [(gain.gradient(theta + h * e) - gain.gradient(theta - h * e)) / (2 * h) for e in eye]
    )
    np.testing.assert_allclose(gain.hessian(theta), fd_hess, rtol=1e-5, atol=1e-5)


def test_divergence_is_zero_at_itself_positive_elsewhere_infinite_outside() -> None:
    """D(a || a) = 0, D(a || b) > 0 for b != a, and D = inf when a is not consistent."""
    rng = np.random.default_rng(9)
    gain = _gain()
    a = np.concatenate([consistent_parameters(rng, 2), [0.1, 0.2]])
    b = np.concatenate([consistent_parameters(rng, 2), [0.3, 0.0]])
    assert abs(gain.divergence(a, a)) < 1e-12
    assert gain.divergence(a, b) > 0.0
    outside = a.copy()
    outside[0] = -1.0
    assert gain.divergence(outside, b) == np.inf


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [({"nbodies": 3}, "nbodies"), ({"nbodies": 0}, "nbodies"), ({"signed": [True]}, "signed")],
)
def test_bad_sizes_are_named(kwargs: dict, name: str) -> None:
    """Too many or no bodies, or a wrong number of sign flags, raise ParameterError naming it."""
    options = {"nbodies": 2, **kwargs}
    with pytest.raises(ParameterError) as info:
        LogDetPotential(np.eye(22), options.pop("nbodies"), **options)
    assert info.value.name == name


def test_check_refuses_an_inconsistent_start() -> None:
    """check() raises on a body with an indefinite pseudo-inertia and on a negative friction."""
    rng = np.random.default_rng(8)
    gain = _gain()
    good = np.concatenate([consistent_parameters(rng, 2), [0.0, 0.1]])
    gain.check(good)
    bad_body = good.copy()
    bad_body[10] = -1.0  # body 1's mass
    with pytest.raises(ParameterError, match="body 1"):
        gain.check(bad_body)
    bad_friction = good.copy()
    bad_friction[20] = -0.1
    with pytest.raises(ParameterError, match="friction"):
        gain.check(bad_friction)
