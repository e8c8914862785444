"""Figures of sweeps and tuning runs: one figure per swept key, and the tuner's convergence.

:func:`sweep_key_figure` shows each metric of a sweep against one swept key
(every run as a dot, the mean over the other keys as a line);
:func:`convergence_figure` shows the cost of every trial of ``fracpin tune``
and the best so far, against the cost of the file's own values.
"""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from ..studies.experiment_file import OBJECTIVES
from ..studies.sweep import SweepOutcome
from ..studies.tuning import TuneOutcome

__all__ = ["METRIC_LABELS", "convergence_figure", "sweep_key_figure"]

METRIC_LABELS = {
    "param_error": "parameter error [-]",
    "tracking_rms": "tracking RMS [rad]",
    "held_out_torque": "held-out torque error [-]",
}


def _label(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:g}"
    if isinstance(value, str):
        return value
    return json.dumps(value)


def sweep_key_figure(outcome: SweepOutcome, key: str) -> Figure:
    """Each metric against the values of ``key`` (last trajectory period; failed runs left out)."""
    values: list[Any] = []
    for run in outcome.runs:
        if run.values[key] not in values:
            values.append(run.values[key])
    numeric = all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)
    x_of = {_label(v): (float(v) if numeric else float(i)) for i, v in enumerate(values)}
    fig = Figure(figsize=(4.0 * len(OBJECTIVES), 3.4), layout="constrained")
    axes = fig.subplots(1, len(OBJECTIVES))
    for ax, metric in zip(axes, OBJECTIVES, strict=True):
        xs, ys = [], []
        for run in outcome.runs:
            record = outcome.records.get(run.index)
            if record is None or record.status != "ok":
                continue
            xs.append(x_of[_label(run.values[key])])
            ys.append(getattr(record, metric))
        ax.plot(xs, ys, "o", alpha=0.6, label="runs")
        means = []
        for x in x_of.values():
            picked = [y for xi, y in zip(xs, ys, strict=True) if xi == x and math.isfinite(y)]
            means.append((x, float(np.mean(picked)) if picked else math.nan))
        ax.plot(*zip(*sorted(means), strict=True), "-", label="mean")
        if not numeric:
            ax.set_xticks(list(x_of.values()), list(x_of), rotation=20)
        if ys and min(ys) > 0:
            ax.set_yscale("log")
        ax.set_xlabel(key)
        ax.set_ylabel(METRIC_LABELS[metric])
        ax.grid(True, which="both", alpha=0.3)
    axes[0].legend()
    fig.suptitle(f"Sweep over {key} (statistics over the last trajectory period)")
    return fig


def convergence_figure(outcome: TuneOutcome) -> Figure:
    """Cost of every trial, the best so far, and the file's own values' cost."""
    trials = outcome.trials
    index = np.array([t.index for t in trials[1:]], dtype=float)
    cost = np.array([t.cost for t in trials[1:]], dtype=float)
    best = np.fmin.accumulate(np.where(np.isfinite(cost), cost, np.inf)) if cost.size else cost
    fig = Figure(figsize=(7, 3.8), layout="constrained")
    ax = fig.add_subplot()
    ok = np.isfinite(cost)
    ax.plot(index[ok], cost[ok], "o", alpha=0.5, label="trial")
    if np.any(~ok):
        top = float(np.max(cost[ok])) if np.any(ok) else 1.0
        ax.plot(index[~ok], np.full(int(np.sum(~ok)), top), "x", color="C3", label="failed")
    ax.step(index, best, where="post", color="C1", label="best so far")
    base = trials[0].cost
    if math.isfinite(base):
        ax.axhline(base, color="k", ls="--", lw=1, label="the file's own values")
    ax.set_yscale("log")
    ax.set_xlabel("trial")
    ax.set_ylabel("cost")
    ax.set_title(f"Tuning ({outcome.engine}): {outcome.space.dim} coordinates")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    return fig
