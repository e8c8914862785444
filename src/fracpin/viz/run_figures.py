r"""Figures of one adaptation run, as a researcher reads it (``fracpin simulate``).

- :func:`plot_parameter_summary`: the relative error of every *named*
  parameter over the last window (mean, and its range as a bar), and the
  estimate against the truth for the few parameters with the largest errors;
- :func:`plot_joint_motion`: :math:`q_j` against :math:`q_{d,j}` per joint,
  in rad or m;
- :func:`plot_convergence`: the Lyapunov function :math:`V(t)`,
  :math:`\|s\|` and :math:`\|e_i\|`;
- :func:`plot_torques_against_limits`: each joint's torque [N·m or N] against
  its URDF effort limit;
- :func:`plot_prediction`: the torque the final estimate predicts on a
  held-out motion, against the true one.

:func:`run_title` gives each figure a title with the robot, the order(s), the
gain and the seed. Units come from the run's metadata
(``position_units``/``effort_units``: m and N for prismatic joints).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import ArrayLike

from ..errors import DimensionError
from ..simulation.result import SimulationResult
from .figures import MAX_POINTS, new_figure, shared_time_axes

LARGEST = 4
"""Parameters with the largest final errors drawn over time by :func:`plot_parameter_summary`."""


def run_title(result: SimulationResult, what: str) -> str:
    """``"<what>: ur5, α = 1, least-squares gain, seed 0"`` from the run's metadata."""
    meta = result.metadata or {}
    found = meta.get("controller")
    controller: dict[str, Any] = found if isinstance(found, dict) else {}
    alphas = meta.get("alphas") or controller.get("alphas") or []
    if isinstance(alphas, list | tuple) and len(alphas) > 1:
        order = "bank α = " + ", ".join(f"{float(a):g}" for a in alphas)
    elif isinstance(alphas, list | tuple) and alphas:
        order = f"α = {float(alphas[0]):g}"
    else:
        order = ""
    gain = meta.get("gain") or controller.get("gain")
    parts = [
        str(meta.get("robot", "")),
        order,
        f"{str(gain).replace('_', '-')} gain" if gain else "",
        f"seed {meta['seed']}" if "seed" in meta else "",
    ]
    return f"{what}: " + ", ".join(part for part in parts if part)


def _units(result: SimulationResult, key: str, default: str) -> list[str]:
    nv = result.v.shape[1]
    units = list((result.metadata or {}).get(key) or [])
    return units if len(units) == nv else [default] * nv


def _names(result: SimulationResult) -> list[str]:
    nv = result.v.shape[1]
    names = list((result.metadata or {}).get("joint_names") or [])
    return names if len(names) == nv else [f"joint {j + 1}" for j in range(nv)]


def _window(result: SimulationResult, window: float | None) -> np.ndarray:
    """Mask of the last ``window`` seconds (default: the last 10 % of the run)."""
    t = result.t
    span = float(t[-1] - t[0]) if t.size else 0.0
    width = 0.1 * span if window is None else min(float(window), span)
    return t >= t[-1] - width if t.size else np.zeros(0, dtype=bool)


def _step(n: int) -> int:
    return max(1, int(np.ceil(n / MAX_POINTS)))


def plot_parameter_summary(
    result: SimulationResult,
    theta_true: ArrayLike,
    *,
    names: Sequence[str] | None = None,
    window: float | None = None,
    largest: int = LARGEST,
) -> Figure:
    r"""Error per named parameter over the last window, and the worst estimates over time.

    The estimates oscillate with the motion, so one instant would misreport
    them: the top axis shows, for each parameter, the mean over the window of
    :math:`|\hat\theta_i - \theta_i^*| / \max(|\theta_i^*|, 10^{-3}\|\theta^*\|_\infty)`
    (a dot) and its range over the window (a bar). The bottom axis draws
    :math:`\hat\theta_i(t)` and :math:`\theta_i^*` for the ``largest``
    parameters of largest mean error.

    Args:
        result: The run (its ``theta`` rows are the estimates).
        theta_true: True parameters ``(dim,)``.
        names: Parameter names (default ``metadata["parameter_names"]``, else θ1...).
        window: Length of the window [s] (default the last 10 % of the run);
            give the trajectory's period.
        largest: How many parameters to draw over time.

    Returns:
        The figure.
    """
    theta = np.asarray(result.theta, dtype=float)
    truth = np.asarray(theta_true, dtype=float)
    if theta.ndim != 2 or theta.shape[1] == 0 or truth.shape != (theta.shape[1],):
        raise DimensionError(
            f"theta_true must have one entry per estimated parameter ({theta.shape[1:]}),"
            f" got {truth.shape}",
            name="theta_true", expected=theta.shape[1:], got=truth.shape,
        )  # fmt: skip
    dim = truth.size
    labels = list(names or (result.metadata or {}).get("parameter_names") or [])
    if len(labels) != dim:
        labels = [f"θ{i + 1}" for i in range(dim)]
    scale = np.maximum(np.abs(truth), 1e-3 * max(float(np.max(np.abs(truth))), 1e-300))
    mask = _window(result, window)
    errors = np.abs(theta[mask] - truth) / scale
    mean, low, high = errors.mean(axis=0), errors.min(axis=0), errors.max(axis=0)
    order = np.argsort(-mean)
    fig = new_figure(2, height=3.0, width=max(7.5, min(0.28 * dim + 2.0, 16.0)))
    top, bottom = fig.subplots(2, 1)
    x = np.arange(dim)
    top.vlines(x, np.maximum(low[order], 1e-16), np.maximum(high[order], 1e-16), color="C0")
    top.plot(x, np.maximum(mean[order], 1e-16), "o", color="C0", ms=3, label="mean over window")
    top.set_yscale("log")
    top.set_xticks(x, [labels[i] for i in order], rotation=90, fontsize="x-small")
    top.set_ylabel("relative error [-]")
    span = float(result.t[mask][-1] - result.t[mask][0]) if mask.any() else 0.0
    top.set_title(f"error per parameter over the last {span:.3g} s (bar: range)", fontsize="small")
    top.grid(True, which="both", alpha=0.3)
    step = _step(len(result.t))
    for rank, i in enumerate(order[: max(0, int(largest))]):
        color = f"C{rank % 10}"
        bottom.plot(result.t[::step], theta[::step, i], color=color, lw=1.1, label=f"{labels[i]}")
        bottom.axhline(truth[i], color=color, ls="--", lw=0.9)
    bottom.set_xlabel("time [s]")
    bottom.set_ylabel("estimate (SI); dashed: true")
    bottom.set_title(f"the {min(largest, dim)} largest errors over time", fontsize="small")
    bottom.grid(True, alpha=0.3)
    bottom.legend(fontsize="x-small", loc="best", ncols=2)
    fig.suptitle(run_title(result, "Parameters"))
    return fig


def plot_joint_motion(result: SimulationResult) -> Figure:
    r"""Each joint's :math:`q_j` against :math:`q_{d,j}` [rad or m].

    Robots with continuous joints store configurations, not angles: for them
    the axes show the tracking error :math:`q \ominus q_d` instead.
    """
    names, units = _names(result), _units(result, "position_units", "rad")
    nv = len(names)
    angles = result.q.shape[1] == nv
    fig = new_figure(1)
    axes = shared_time_axes(fig, nv)
    step = _step(len(result.t))
    t = result.t[::step]
    for j, ax in enumerate(axes):
        if angles:
            ax.plot(t, result.q_d[::step, j], color="k", ls="--", lw=1.0, label="q_d")
            ax.plot(t, result.q[::step, j], color="C0", lw=1.1, label="q")
            ax.set_ylabel(f"{names[j]} [{units[j]}]")
        else:
            ax.plot(t, result.tracking_error[::step, j], color="C0", lw=1.0)
            ax.set_ylabel(f"{names[j]}: q ⊖ q_d [{units[j]}]")
        ax.grid(True, alpha=0.3)
    if angles and axes:
        axes[0].legend(fontsize="small", loc="best")
    fig.suptitle(run_title(result, "Tracking"))
    return fig


def plot_convergence(result: SimulationResult) -> Figure:
    r""":math:`V(t)`, :math:`\|s(t)\|` and :math:`\|e_i(t)\|` on log scales.

    Axes whose quantity was not recorded (all NaN) are left out.
    """
    series = {
        "V (Lyapunov) [J]": np.asarray(result.V, dtype=float),
        "‖s‖ [rad/s or m/s]": np.linalg.norm(np.asarray(result.s, dtype=float), axis=1),
        "‖e_i‖ [N·m or N]": np.linalg.norm(
            np.asarray(result.e_i, dtype=float).reshape(len(result.t), -1), axis=1
        ),
    }
    shown = {key: value for key, value in series.items() if np.any(np.isfinite(value))}
    fig = new_figure(1)
    axes = shared_time_axes(fig, max(1, len(shown)))
    step = _step(len(result.t))
    for ax, (label, value) in zip(axes, shown.items(), strict=False):
        positive = np.where(value > 0, value, np.nan)[::step]
        ax.semilogy(result.t[::step], positive, lw=1.1)
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle(run_title(result, "Convergence"))
    return fig


def plot_torques_against_limits(result: SimulationResult, effort_limits: ArrayLike) -> Figure:
    """Each joint's applied torque [N·m or N] with its URDF effort limit dashed (±)."""
    limits = np.broadcast_to(np.asarray(effort_limits, dtype=float), (result.v.shape[1],))
    names, units = _names(result), _units(result, "effort_units", "N·m")
    fig = new_figure(1)
    axes = shared_time_axes(fig, len(names))
    step = _step(len(result.t))
    for j, ax in enumerate(axes):
        tau = result.tau[::step, j]
        ax.plot(result.t[::step], tau, color="C0", lw=1.0)
        if np.isfinite(limits[j]) and limits[j] > 0:
            for sign in (1.0, -1.0):
                ax.axhline(sign * limits[j], color="C3", ls="--", lw=0.9)
            peak = float(np.max(np.abs(result.tau[:, j]))) / limits[j]
            ax.set_title(f"peak {100 * peak:.3g} % of the limit", fontsize="x-small", loc="right")
        ax.set_ylabel(f"{names[j]} [{units[j]}]")
        ax.grid(True, alpha=0.3)
    fig.suptitle(run_title(result, "Torques (dashed: URDF effort limits)"))
    return fig


def plot_prediction(
    result: SimulationResult, t: ArrayLike, tau_true: ArrayLike, tau_hat: ArrayLike
) -> Figure:
    """The torque the final estimate predicts on a held-out motion, against the true torque.

    Args:
        result: The run (for names, units and the title).
        t: Times of the held-out motion ``(N,)`` [s].
        tau_true: True torques ``(N, nv)``.
        tau_hat: Predicted torques ``(N, nv)``.
    """
    times = np.asarray(t, dtype=float)
    true, hat = np.asarray(tau_true, dtype=float), np.asarray(tau_hat, dtype=float)
    names, units = _names(result), _units(result, "effort_units", "N·m")
    if true.shape != (times.size, len(names)) or hat.shape != true.shape:
        raise DimensionError(
            f"tau_true and tau_hat must be ({times.size}, {len(names)}), got {true.shape}"
            f" and {hat.shape}",
            name="tau_hat", expected=(times.size, len(names)), got=hat.shape,
        )  # fmt: skip
    fig = new_figure(1)
    axes = shared_time_axes(fig, len(names))
    for j, ax in enumerate(axes):
        ax.plot(times, true[:, j], color="k", ls="--", lw=1.0, label="true")
        ax.plot(times, hat[:, j], color="C1", lw=1.1, label="predicted")
        ax.set_ylabel(f"{names[j]} [{units[j]}]")
        ax.grid(True, alpha=0.3)
    if axes:
        axes[0].legend(fontsize="small", loc="best")
    error = float(np.sqrt(np.mean((hat - true) ** 2) / max(np.mean(true**2), 1e-300)))
    fig.suptitle(run_title(result, f"Held-out torque prediction (RMS error {100 * error:.3g} %)"))
    return fig


__all__ = [
    "LARGEST",
    "plot_convergence",
    "plot_joint_motion",
    "plot_parameter_summary",
    "plot_prediction",
    "plot_torques_against_limits",
    "run_title",
]
