r"""Zero-phase smoothing of logged joint positions and their one differentiation.

Logs of real arms carry positions (encoders), often no velocity and never
acceleration. :func:`zero_phase_velocity` low-passes the positions with a
Butterworth filter run forwards and backwards (``scipy.signal.sosfiltfilt``:
zero phase, so no lag between positions and torques, and magnitude
:math:`|H_B(j\omega)|^2`), then differentiates them *once* by central
differences (second order, zero phase). Acceleration is never formed: the
identification uses the acceleration-free filtered regressor
(:mod:`fracpin.regressors.filtered`), which differences the momentum
:math:`M(q)\dot q` over one period instead.

The smoothing is a denoising of the measurements, exact for the part of the
motion below ``cutoff``: choose it above the motion's bandwidth (an excitation
of harmonics up to 1 Hz is untouched by 20 Hz) and below the noise. The first
and last ``edge_samples`` samples, where a two-pass filter is least accurate,
are best left out (:func:`edge_samples`).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.signal
from numpy.typing import ArrayLike

from ..errors import ParameterError
from ..types import FloatArray
from ..validation import positive_scalar

__all__ = ["edge_samples", "zero_phase_velocity"]


def _design(cutoff: float, dt: float, order: int) -> FloatArray:
    cutoff = positive_scalar(cutoff, "velocity_cutoff")
    nyquist = 0.5 / positive_scalar(dt, "dt")
    if not cutoff < nyquist:
        raise ParameterError(
            f"velocity_cutoff {cutoff} Hz must be below the Nyquist frequency {nyquist:g} Hz"
            f" of the log (period {dt:g} s)",
            name="velocity_cutoff",
            value=cutoff,
            expected=f"(0, {nyquist:g}) Hz",
        )
    if isinstance(order, bool) or not isinstance(order, int) or order < 1:
        raise ParameterError(
            f"filter order must be an integer >= 1, got {order!r}",
            name="order",
            value=order,
            expected=">= 1",
        )
    return np.asarray(scipy.signal.butter(order, cutoff, fs=1.0 / dt, output="sos"))


def edge_samples(cutoff: float, dt: float) -> int:
    """Samples at each end of a segment where the two-pass filter settles (~1/cutoff)."""
    return math.ceil(1.0 / (positive_scalar(cutoff, "velocity_cutoff") * dt))


def zero_phase_velocity(
    q: ArrayLike,
    dt: float,
    cutoff: float,
    *,
    v: ArrayLike | None = None,
    order: int = 4,
) -> tuple[FloatArray, FloatArray]:
    """Smooth positions (zero phase) and differentiate them once.

    Args:
        q: Joint positions ``(N, nv)`` [rad or m], uniform in time.
        dt: Sample period [s].
        cutoff: Butterworth cut-off frequency [Hz].
        v: Measured velocities ``(N, nv)``: smoothed by the same filter and
            returned instead of the derivative (then nothing is differentiated).
        order: Butterworth order (each pass).

    Returns:
        ``(q_smooth, v_smooth)``, both ``(N, nv)``.

    Raises:
        ParameterError: Cut-off at or above the Nyquist frequency, or fewer
            samples than the filter needs.
    """
    sos = _design(cutoff, dt, order)
    positions = np.asarray(q, dtype=float)
    # odd extension over a few cut-off periods: the two-pass transients die out in the padding
    pad = 6 * edge_samples(cutoff, dt)
    if positions.shape[0] <= 3 * (2 * sos.shape[0] + 1):
        raise ParameterError(
            f"a segment of {positions.shape[0]} samples is too short for the zero-phase"
            f" filter (needs more than {3 * (2 * sos.shape[0] + 1)})",
            name="q",
            value=positions.shape[0],
            expected=f"> {3 * (2 * sos.shape[0] + 1)} samples",
        )
    pad = min(pad, positions.shape[0] - 1)
    smooth = scipy.signal.sosfiltfilt(sos, positions, axis=0, padlen=pad)
    if v is not None:
        velocity = np.asarray(v, dtype=float)
        return smooth, scipy.signal.sosfiltfilt(sos, velocity, axis=0, padlen=pad)
    return smooth, np.gradient(smooth, dt, axis=0, edge_order=2)
