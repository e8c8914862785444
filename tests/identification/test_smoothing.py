"""Tests of fracpin.identification.smoothing: zero-phase smoothing and one differentiation."""

from __future__ import annotations

import numpy as np
import pytest

from fracpin.errors import ParameterError
from fracpin.identification.smoothing import edge_samples, zero_phase_velocity


def test_sine_has_no_lag_and_the_right_derivative() -> None:
    """Below the cut-off, positions are unchanged and the velocity is the derivative (no lag)."""
    dt = 1e-3
    t = np.arange(0.0, 4.0, dt)
    q = np.sin(2 * np.pi * 0.5 * t)[:, None]
    smooth, v = zero_phase_velocity(q, dt, 20.0)
    inner = slice(edge_samples(20.0, dt), -edge_samples(20.0, dt))
    np.testing.assert_allclose(smooth[inner], q[inner], atol=1e-6)
    truth = (np.pi * np.cos(2 * np.pi * 0.5 * t))[:, None]
    np.testing.assert_allclose(v[inner], truth[inner], atol=1e-4)


def test_noise_is_reduced() -> None:
    """Position noise 1e-4 rad gives velocity noise far below the raw difference's."""
    rng = np.random.default_rng(0)
    dt = 1e-3
    t = np.arange(0.0, 4.0, dt)
    clean = np.sin(t)[:, None]
    noisy = clean + 1e-4 * rng.standard_normal(clean.shape)
    _, v = zero_phase_velocity(noisy, dt, 20.0)
    raw = np.gradient(noisy[:, 0], dt)
    inner = slice(100, -100)
    error = np.std(v[inner, 0] - np.cos(t[inner]))
    assert error < 0.05 * np.std(raw[inner] - np.cos(t[inner]))


def test_measured_velocity_is_smoothed_not_differentiated() -> None:
    """With v given, the returned velocity is v smoothed (a constant stays itself)."""
    q = np.linspace(0.0, 1.0, 1000)[:, None]
    v = np.full((1000, 1), 7.0)
    _, out = zero_phase_velocity(q, 1e-3, 20.0, v=v)
    np.testing.assert_allclose(out, 7.0, rtol=1e-9)


def test_cutoff_above_nyquist_is_refused() -> None:
    """A cut-off at or above the Nyquist frequency raises ParameterError."""
    with pytest.raises(ParameterError, match="Nyquist"):
        zero_phase_velocity(np.zeros((100, 1)), 1e-3, 500.0)


def test_too_short_segment_is_refused() -> None:
    """Fewer samples than the two-pass filter pads raise ParameterError."""
    with pytest.raises(ParameterError, match="too short"):
        zero_phase_velocity(np.zeros((10, 1)), 1e-3, 20.0)
