"""Tests of fracpin.simulation.statistics (window mean, mean |.|, range)."""

from __future__ import annotations

import numpy as np
import pytest

from fracpin.errors import DimensionError, ParameterError
from fracpin.simulation.statistics import (
    last_period,
    norm_error_statistics,
    parameter_error_statistics,
    window_mask,
    window_statistics,
)


def test_sine_over_its_last_period() -> None:
    """Over one period of a sine: mean 0, mean |.| 2A/pi, range [-A, A]."""
    t = np.linspace(0.0, 10.0, 100_001)
    x = np.column_stack([3.0 * np.sin(2 * np.pi * t), 1.0 + 0.0 * t])
    stats = window_statistics(t, x, 1.0)
    np.testing.assert_allclose(stats.mean, [0.0, 1.0], atol=1e-4)
    np.testing.assert_allclose(stats.mean_abs, [6.0 / np.pi, 1.0], rtol=1e-3)
    np.testing.assert_allclose(stats.minimum, [-3.0, 1.0], rtol=1e-6)
    np.testing.assert_allclose(stats.maximum, [3.0, 1.0], rtol=1e-6)
    np.testing.assert_allclose(stats.range, [6.0, 0.0], rtol=1e-6)
    assert stats.start == pytest.approx(9.0)
    assert stats.end == 10.0
    assert stats.samples == 10_001


def test_the_last_instant_misrepresents_an_oscillating_estimate() -> None:
    """An estimate swinging around the truth: the last sample says 0 %, the window says 64 %."""
    t = np.linspace(0.0, 2.0, 2001)
    truth = np.array([2.0, 4.0])
    theta = np.column_stack([2.0 * (1.0 + np.sin(2 * np.pi * t)), 4.0 + 0.0 * t])
    stats = parameter_error_statistics(t, theta, truth, 1.0)
    assert abs(theta[-1, 0] - truth[0]) < 1e-12
    assert stats.mean_abs[0] == pytest.approx(2.0 / np.pi, rel=5e-3)
    assert stats.minimum[0] == pytest.approx(-1.0)
    assert stats.maximum[0] == pytest.approx(1.0)
    assert stats.mean_abs[1] == 0.0
    whole = norm_error_statistics(t, theta, truth, 1.0)
    expected = np.abs(2.0 * np.sin(2 * np.pi * t[t >= 1.0])) / np.linalg.norm(truth)
    assert whole.mean[0] == pytest.approx(expected.mean(), rel=1e-12)


def test_zero_true_parameter_gives_absolute_error() -> None:
    """A parameter whose true value is 0 is scored by its absolute error."""
    t = np.arange(5.0)
    stats = parameter_error_statistics(t, np.full((5, 1), -0.25), np.zeros(1), 10.0)
    assert stats.mean_abs[0] == 0.25
    assert stats.minimum[0] == -0.25


def test_window_longer_than_run_and_period() -> None:
    """A window longer than the run takes every sample; last_period reads the period."""
    t = np.linspace(0.0, 1.0, 11)
    assert window_mask(t, 5.0).all()
    assert window_mask(t, 1e-9).sum() == 1

    class Periodic:
        period = 2.5

    class Aperiodic:
        period = float("inf")

    assert last_period(Periodic()) == 2.5
    assert last_period(Aperiodic(), default=1.5) == 1.5
    assert last_period(object()) == 1.0


def test_bad_input_raises_a_fracpin_error() -> None:
    """Bad windows, empty times, mismatched rows, a zero truth: specific FracpinErrors."""
    t = np.linspace(0.0, 1.0, 11)
    with pytest.raises(ParameterError, match="window"):
        window_statistics(t, t, 0.0)
    with pytest.raises(ParameterError, match="window"):
        window_statistics(t, t, float("nan"))
    with pytest.raises(DimensionError, match="non-empty"):
        window_mask(np.zeros(0), 1.0)
    with pytest.raises(DimensionError, match="one row per time"):
        window_statistics(t, np.zeros((10, 2)), 1.0)
    with pytest.raises(DimensionError, match="same number of parameters"):
        parameter_error_statistics(t, np.zeros((11, 3)), np.ones(2), 1.0)
    with pytest.raises(ParameterError, match="zero"):
        norm_error_statistics(t, np.zeros((11, 2)), np.zeros(2), 1.0)
