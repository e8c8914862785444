"""Tests for the sweep and tuning figures."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fracpin.studies.experiment_file import ExperimentConfig
from fracpin.studies.experiment_run import RunRecord
from fracpin.studies.search_space import SearchSpace
from fracpin.studies.sweep import SweepOutcome, SweepRun
from fracpin.studies.tuning import Trial, TuneOutcome
from fracpin.viz.sweep_figures import convergence_figure, sweep_key_figure


def test_sweep_figure_has_one_panel_per_metric_and_skips_failures() -> None:
    """Three panels (one a metric); a failed run is not drawn; a list-valued key is categorical."""
    base = ExperimentConfig()
    runs = [SweepRun(i, {"Gamma": [1.0, float(i + 1)]}, base) for i in range(3)]
    records = {0: RunRecord(0.1, 1e-3, 0.2, 1.0, "ok"), 1: RunRecord(0.05, 2e-3, 0.1, 1.0, "ok"),
               2: RunRecord.failure("diverged", 1.0)}  # fmt: skip
    fig = sweep_key_figure(SweepOutcome(runs, records, 0, True, Path(".")), "Gamma")
    axes = fig.get_axes()
    assert len(axes) == 3
    assert len(axes[0].lines[0].get_xdata()) == 2  # the failed run is left out


def test_convergence_figure_best_so_far_is_monotone() -> None:
    """The best-so-far line never rises; the baseline is a horizontal line."""
    base = ExperimentConfig.from_mapping({"trajectory": "paper"})
    space = SearchSpace({"lam_f": {"low": 50.0, "high": 200.0}}, base, {"lam_f": 120.0})
    costs = [0.5, 0.4, 0.6, 0.2, float("nan")]
    trials = [
        Trial(i, int(i > 0), np.array([0.5]), {"lam_f": 100.0}, {"lam_f": 100.0},
              RunRecord(c, 0.0, 0.0, 1.0, "ok" if c == c else "error: x"), c)
        for i, c in enumerate(costs)
    ]  # fmt: skip
    fig = convergence_figure(TuneOutcome(space, trials, "cmaes", True))
    best = next(line for line in fig.get_axes()[0].lines if line.get_label() == "best so far")
    y = np.asarray(best.get_ydata(), dtype=float)
    assert np.all(np.diff(y) <= 0)
    assert y[-1] == 0.2
