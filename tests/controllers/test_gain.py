"""Tests of fracpin.controllers.gain (implicit composite step, least-squares gain)."""

from __future__ import annotations

import numpy as np
import pytest

import fracpin as fp
from fracpin.controllers import AdaptationGain


def _spd(rng: np.random.Generator, n: int) -> np.ndarray:
    a = rng.standard_normal((n, n))
    return a @ a.T + n * np.eye(n)


@pytest.mark.parametrize("kind", ["constant", "least_squares"])
@pytest.mark.parametrize("weighted", [False, True])
@pytest.mark.parametrize("diagonal", [False, True])
def test_step_solves_the_implicit_equation(kind: str, weighted: bool, diagonal: bool) -> None:
    """(I + dt P W'RW) theta+ = theta - dt P (Y's - W'Ry) holds for the returned theta+."""
    rng = np.random.default_rng(1)
    Gamma = np.diag(1.0 + rng.random(5)) if diagonal else _spd(rng, 5)
    R = _spd(rng, 3) if weighted else np.eye(3)
    dt = 1e-2
    gain = AdaptationGain(Gamma, kind, dt, R=R if weighted else None)
    W = 10.0 * rng.standard_normal((3, 5))
    theta, Yts, y = rng.standard_normal(5), rng.standard_normal(5), rng.standard_normal(3)
    new = gain.step(theta, Yts, W, y)
    lhs = (np.eye(5) + dt * Gamma @ W.T @ R @ W) @ new
    np.testing.assert_allclose(lhs, theta - dt * Gamma @ (Yts - W.T @ R @ y), rtol=1e-10)
    information = np.linalg.inv(Gamma) + (dt * W.T @ R @ W if kind == "least_squares" else 0.0)
    np.testing.assert_allclose(gain.P_inv, information, rtol=1e-12)


def test_stable_for_any_gain() -> None:
    """With a huge gain the step contracts the identification error instead of diverging."""
    rng = np.random.default_rng(2)
    W = rng.standard_normal((6, 4))
    theta_star = rng.standard_normal(4)
    gain = AdaptationGain(1e8 * np.eye(4), "constant", 1e-2)
    theta = np.zeros(4)
    for _ in range(3):
        theta = gain.step(theta, np.zeros(4), W, W @ theta_star)
    np.testing.assert_allclose(theta, theta_star, atol=1e-8)


def test_least_squares_information_accumulates() -> None:
    """Without forgetting, P^-1 grows by dt W'W each step from Gamma^-1."""
    rng = np.random.default_rng(3)
    Gamma = _spd(rng, 3)
    gain = AdaptationGain(Gamma, "least_squares", 0.01)
    total = np.linalg.inv(Gamma)
    for _ in range(4):
        W = rng.standard_normal((2, 3))
        gain.step(np.zeros(3), np.zeros(3), W, np.zeros(2))
        total = total + 0.01 * W.T @ W
    np.testing.assert_allclose(gain.P_inv, total, rtol=1e-12)
    gain.reset()
    np.testing.assert_allclose(gain.P_inv, np.linalg.inv(Gamma), rtol=1e-12)


def test_forgetting_keeps_trace_bounded_and_recovers_gain() -> None:
    """Bounded-gain forgetting: tr P never exceeds k0 and P regrows when excitation stops."""
    gain = AdaptationGain(np.eye(2), "least_squares", 0.01, forgetting=5.0, gain_bound=2.0)
    W = np.array([[3.0, 0.0], [0.0, 3.0]])
    for _ in range(200):
        gain.step(np.zeros(2), np.zeros(2), W, np.zeros(2))
    shrunk = np.trace(np.linalg.inv(gain.P_inv))
    for _ in range(2000):
        gain.step(np.zeros(2), np.zeros(2), np.zeros((2, 2)), np.zeros(2))
        assert np.trace(np.linalg.inv(gain.P_inv)) <= 2.0 + 1e-9
    regrown = np.trace(np.linalg.inv(gain.P_inv))
    assert shrunk < 1.0 < 1.99 < regrown


@pytest.mark.parametrize(
    ("args", "kwargs", "name"),
    [
        ((np.eye(2), "kalman", 0.1), {}, "gain"),
        ((np.eye(2), "constant", 0.0), {}, "dt"),
        ((-np.eye(2), "constant", 0.1), {}, "Gamma"),
        ((np.eye(2), "least_squares", 0.1), {"forgetting": -1.0}, "forgetting"),
    ],
)
def test_bad_arguments_are_named(args: tuple, kwargs: dict, name: str) -> None:
    """Unknown gain kind, dt <= 0, non-SPD Gamma, negative forgetting: named errors."""
    with pytest.raises(fp.FracpinError) as info:
        AdaptationGain(*args, **kwargs)
    assert info.value.name == name
