"""Tests for fracpin.trajectories."""

from __future__ import annotations

import numpy as np
import pytest

from fracpin.errors import DimensionError, ParameterError
from fracpin.trajectories import Cosine, FourierSeries


def _finite_difference_check(traj, t: np.ndarray) -> None:
    h = 1e-6
    q_p, v_p, _ = traj(t + h)
    q_m, v_m, _ = traj(t - h)
    _, v, a = traj(t)
    np.testing.assert_allclose((q_p - q_m) / (2 * h), v, atol=1e-6)
    np.testing.assert_allclose((v_p - v_m) / (2 * h), a, atol=1e-4)


def test_cosine_starts_at_rest_at_offset():
    """The raised cosine starts with zero velocity at q = offset and peaks at offset + 2A."""
    traj = Cosine(amplitude=[np.pi / 6, np.pi / 4], frequency=1.0, offset=[0.1, -0.2])
    q, v, a = traj(0.0)
    np.testing.assert_allclose(q, [0.1, -0.2])
    np.testing.assert_allclose(v, 0.0, atol=1e-15)
    np.testing.assert_allclose(a, np.array([np.pi / 6, np.pi / 4]) * (2 * np.pi) ** 2)
    q_half, _, _ = traj(0.5)
    np.testing.assert_allclose(q_half, [0.1 + np.pi / 3, -0.2 + np.pi / 2])
    assert traj.period == pytest.approx(1.0)


def test_cosine_derivatives_match_finite_differences():
    """Velocity and acceleration of Cosine are the derivatives of its position."""
    traj = Cosine(amplitude=[0.3, -0.5, 1.0], frequency=[0.5, 1.0, 2.0], phase=[0.0, 0.3, 1.0])
    _finite_difference_check(traj, np.linspace(0.0, 3.0, 31))


def test_fourier_derivatives_match_finite_differences():
    """Velocity and acceleration of FourierSeries are the derivatives of its position."""
    rng = np.random.default_rng(0)
    traj = FourierSeries(rng.normal(size=(3, 4)), rng.normal(size=(3, 4)), 0.2, offset=0.1)
    _finite_difference_check(traj, np.linspace(0.0, 5.0, 41))


def test_fourier_at_rest_starts_and_ends_at_rest():
    """With at_rest, v(0) = a(0) = 0, q(0) = start, and the state repeats each period."""
    rng = np.random.default_rng(1)
    start = [0.2, -0.3]
    traj = FourierSeries(
        rng.normal(size=(2, 5)), rng.normal(size=(2, 5)), 0.1, at_rest=True, start=start
    )
    for t in (0.0, traj.period, 3 * traj.period):
        q, v, a = traj(t)
        np.testing.assert_allclose(q, start, atol=1e-12)
        np.testing.assert_allclose(v, 0.0, atol=1e-12)
        np.testing.assert_allclose(a, 0.0, atol=1e-12)


def test_vectorised_evaluation_matches_scalar_calls():
    """Evaluating on an array of times gives the rows of scalar evaluations."""
    rng = np.random.default_rng(2)
    traj = FourierSeries(rng.normal(size=(4, 3)), rng.normal(size=(4, 3)), 0.25)
    t = np.linspace(0.0, 4.0, 9)
    Q, V, A = traj(t)
    assert Q.shape == V.shape == A.shape == (9, 4)
    for k, tk in enumerate(t):
        q, v, a = traj(float(tk))
        np.testing.assert_allclose(Q[k], q)
        np.testing.assert_allclose(V[k], v)
        np.testing.assert_allclose(A[k], a)


def test_bad_shapes():
    """Mismatched per-joint arguments and coefficient arrays raise DimensionError."""
    with pytest.raises(DimensionError):
        Cosine(amplitude=[1.0, 2.0], frequency=[1.0, 2.0, 3.0])
    with pytest.raises(DimensionError):
        FourierSeries(np.zeros((2, 3)), np.zeros((2, 4)), 0.1)


def test_non_numeric_input_is_a_fracpin_error():
    """Strings as amplitude or time raise ParameterError, not a numpy ValueError."""
    with pytest.raises(ParameterError, match="amplitude"):
        Cosine(amplitude="big", frequency=1.0)
    with pytest.raises(ParameterError, match="t must be numeric"):
        Cosine(amplitude=1.0, frequency=1.0)("now")


def test_fourier_start_of_configuration_size_is_a_clear_error():
    """Start with nq entries (robot.neutral() of a continuous arm) names the fix, not numpy."""
    with pytest.raises(DimensionError, match="ManifoldTrajectory") as info:
        FourierSeries(np.zeros((6, 2)), np.zeros((6, 2)), 0.2, start=np.zeros(9))
    assert info.value.name == "start"
    assert info.value.got == (9,)
    np.testing.assert_allclose(
        FourierSeries(np.zeros((2, 2)), np.zeros((2, 2)), 0.2, start=0.5)(0.0)[0], [0.5, 0.5]
    )
