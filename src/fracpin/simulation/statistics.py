r"""Statistics over a window of a run: mean, mean :math:`|\cdot|` and range, never one instant.

Adaptive estimates oscillate at the trajectory's frequency until they have
converged, so the value at the last sample can be anywhere in the swing (on
the paper's case, with the constant gain, :math:`\hat\theta_4` ranges from
:math:`-8\,\%` to :math:`+66\,\%` of :math:`\theta_4^*` within the last second).
Every convergence number fracpin reports is therefore taken over the last
trajectory period: :func:`window_statistics` gives, per column, the mean, the
mean absolute value and the range over ``t >= t_end - window``;
:func:`parameter_error_statistics` applies it to the signed relative error of
each parameter and :func:`norm_error_statistics` to the relative error of the
whole vector, :math:`|\hat\theta - \theta^*| / |\theta^*|`.

Example:
    >>> stats = parameter_error_statistics(result.t, result.theta, theta_true, window=1.0)
    >>> stats.mean_abs            # mean |relative error| of each parameter over the last 1 s
    >>> stats.minimum, stats.maximum   # its signed range
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import DimensionError, ParameterError
from ..types import FloatArray

__all__ = [
    "WindowStatistics",
    "last_period",
    "norm_error_statistics",
    "parameter_error_statistics",
    "relative_error",
    "window_mask",
    "window_statistics",
]


@dataclass(frozen=True)
class WindowStatistics:
    """Per-column statistics of a signal over a time window.

    Attributes:
        start: First time of the window [s].
        end: Last time of the window [s].
        samples: Number of samples in the window.
        mean: Mean of each column.
        mean_abs: Mean absolute value of each column.
        minimum: Smallest value of each column.
        maximum: Largest value of each column.
    """

    start: float
    end: float
    samples: int
    mean: FloatArray
    mean_abs: FloatArray
    minimum: FloatArray
    maximum: FloatArray

    @property
    def range(self) -> FloatArray:
        """Peak-to-peak range of each column (``maximum - minimum``)."""
        return np.asarray(self.maximum - self.minimum, dtype=float)

    def as_dict(self, scale: float = 1.0) -> dict[str, Any]:
        """JSON-able dict (lists), every value multiplied by ``scale`` (e.g. 100 for %)."""
        return {
            "window": [self.start, self.end],
            "samples": self.samples,
            "mean": (scale * self.mean).tolist(),
            "mean_abs": (scale * self.mean_abs).tolist(),
            "min": (scale * self.minimum).tolist(),
            "max": (scale * self.maximum).tolist(),
        }


def last_period(trajectory: Any, default: float = 1.0) -> float:
    """The window to report over: the trajectory's period [s] (``default`` if aperiodic).

    Args:
        trajectory: Anything with a ``period`` attribute [s] (``inf`` or missing: aperiodic).
        default: Window for an aperiodic motion [s].
    """
    period = float(getattr(trajectory, "period", math.inf))
    return period if math.isfinite(period) and period > 0.0 else float(default)


def window_mask(t: ArrayLike, window: float) -> np.ndarray:
    """Boolean mask of the samples with ``t >= t[-1] - window`` (at least the last one).

    Args:
        t: Sample times [s], shape (N,), non-decreasing.
        window: Length of the window [s], > 0 (longer than the run: every sample).

    Raises:
        DimensionError: ``t`` is empty or not one-dimensional.
        ParameterError: ``window`` is not a positive number.
    """
    times = np.asarray(t, dtype=float)
    if times.ndim != 1 or times.size == 0:
        raise DimensionError(
            f"t must be a non-empty 1-D array of times, got shape {times.shape}",
            name="t",
            expected="(N,) with N >= 1",
            got=times.shape,
        )
    span = float(window)
    if not (math.isfinite(span) and span > 0.0):
        raise ParameterError(
            f"window must be a positive duration [s], got {window!r}",
            name="window",
            value=window,
            expected="> 0 [s]",
        )
    mask = times >= times[-1] - span * (1.0 + 1e-12)
    mask[-1] = True
    return mask


def window_statistics(t: ArrayLike, values: ArrayLike, window: float) -> WindowStatistics:
    r"""Mean, mean :math:`|\cdot|` and range of each column over the last ``window`` seconds.

    Args:
        t: Sample times [s], shape (N,).
        values: Samples, shape (N,) or (N, p).
        window: Length of the window [s] (e.g. :func:`last_period`).

    Raises:
        DimensionError: ``values`` has not one row per time.
    """
    mask = window_mask(t, window)
    data = np.asarray(values, dtype=float)
    if data.ndim not in (1, 2) or data.shape[0] != mask.size:
        raise DimensionError(
            f"values must have one row per time ({mask.size}), got shape {data.shape}",
            name="values",
            expected=(mask.size, "p"),
            got=data.shape,
        )
    rows = data[mask].reshape(int(mask.sum()), -1)
    times = np.asarray(t, dtype=float)[mask]
    return WindowStatistics(
        start=float(times[0]),
        end=float(times[-1]),
        samples=int(rows.shape[0]),
        mean=rows.mean(axis=0),
        mean_abs=np.abs(rows).mean(axis=0),
        minimum=rows.min(axis=0),
        maximum=rows.max(axis=0),
    )


def relative_error(theta: ArrayLike, theta_true: ArrayLike) -> FloatArray:
    r"""Signed relative error :math:`(\hat\theta_i - \theta^*_i)/|\theta^*_i|` of every parameter.

    Entries with :math:`\theta^*_i = 0` are absolute errors (as in
    :meth:`fracpin.simulation.result.SimulationResult.parameter_error`).

    Args:
        theta: Estimates, shape (..., p).
        theta_true: True parameters, shape (p,).

    Raises:
        DimensionError: The last axes differ.
    """
    estimate = np.asarray(theta, dtype=float)
    truth = np.asarray(theta_true, dtype=float).reshape(-1)
    if estimate.shape[-1:] != truth.shape:
        raise DimensionError(
            f"theta (shape {estimate.shape}) and theta_true (shape {truth.shape})"
            " must have the same number of parameters",
            name="theta_true",
            expected=estimate.shape[-1:],
            got=truth.shape,
        )
    scale = np.where(truth == 0.0, 1.0, np.abs(truth))
    return np.asarray((estimate - truth) / scale, dtype=float)


def parameter_error_statistics(
    t: ArrayLike, theta: ArrayLike, theta_true: ArrayLike, window: float
) -> WindowStatistics:
    r"""Window statistics of each parameter's signed relative error [fraction].

    ``mean_abs`` is the mean :math:`|\hat\theta_i - \theta^*_i|/|\theta^*_i|`
    over the window; ``minimum``/``maximum`` its signed range.

    Args:
        t: Sample times [s], shape (N,).
        theta: Estimates, shape (N, p).
        theta_true: True parameters, shape (p,).
        window: Length of the window [s].
    """
    return window_statistics(t, relative_error(theta, theta_true), window)


def norm_error_statistics(
    t: ArrayLike, theta: ArrayLike, theta_true: ArrayLike, window: float
) -> WindowStatistics:
    r"""Window statistics of :math:`|\hat\theta - \theta^*| / |\theta^*|` (one column) [fraction].

    Args:
        t: Sample times [s], shape (N,).
        theta: Estimates, shape (N, p).
        theta_true: True parameters, shape (p,), not all zero.
        window: Length of the window [s].

    Raises:
        ParameterError: ``theta_true`` is zero.
    """
    truth = np.asarray(theta_true, dtype=float).reshape(-1)
    size = float(np.linalg.norm(truth))
    if size == 0.0:
        raise ParameterError(
            "theta_true is zero: the relative error of the vector is undefined",
            name="theta_true",
            value=theta_true,
            expected="a non-zero parameter vector",
        )
    estimate = np.asarray(theta, dtype=float)
    relative_error(estimate, truth)  # checks the shapes
    error = np.linalg.norm(estimate - truth, axis=-1) / size
    return window_statistics(t, error, window)
