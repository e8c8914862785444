"""Tests for gain tuning on Dask (CMA-ES and the seeded random baseline)."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from _tools import load_tool
from fracpin import paper
from fracpin.errors import ParameterError
from fracpin.studies.engine import open_engine
from fracpin.studies.experiment_file import parse_experiment_file, read_experiment_file
from fracpin.studies.tuning import run_tune

COMMON = """[experiment]
trajectory = "paper"
gain = "constant"
alpha = 1.0
duration = {duration}
dt = 5e-4

[tune]
Gamma = {{scale_low = 1e-4, scale_high = 10.0, log = true, per_element = false}}
"""


@pytest.mark.slow
def test_common_gamma_scale_halves_the_printed_cost(tmp_path: Path) -> None:
    """CMA-ES on a common Γ scale (paper's case, constant gain, 3 s, 24 runs) halves the cost."""
    spec = parse_experiment_file(COMMON.format(duration=3.0))
    with open_engine(workers=2) as engine:
        outcome = run_tune(spec, tmp_path, engine, budget=24, progress=False)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["trials"] == 24
    assert summary["engine"] == "cmaes"
    assert summary["workers"] == 2
    assert summary["best_cost"] <= 0.5 * summary["baseline_cost"]
    assert summary["baseline_cost"] == pytest.approx(outcome.baseline.record.param_error)
    best = read_experiment_file(tmp_path / "best.toml").experiment
    assert best == spec.experiment.replace(Gamma=summary["best"]["Gamma"])
    np.testing.assert_allclose(
        np.asarray(best.Gamma) / np.diag(paper.GAMMA), summary["best"]["Gamma"][0] / 3.423525
    )
    with (tmp_path / "trials.csv").open() as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 25
    assert rows[0]["trial"] == "0"
    assert rows[0]["generation"] == "0"
    assert float(rows[0]["Gamma_scale"]) == pytest.approx(1.0)
    assert min(float(r["cost"]) for r in rows) == pytest.approx(summary["best_cost"])


@pytest.mark.slow
def test_random_search_is_seeded_and_failures_are_trials(tmp_path: Path) -> None:
    """The random baseline repeats with its seed; a diverging candidate is a failed trial."""
    text = COMMON.format(duration=0.3).replace("scale_high = 10.0", "scale_high = 1e4")
    spec = parse_experiment_file(text)
    with open_engine(workers=1) as engine:
        a = run_tune(spec, tmp_path / "a", engine, budget=5, method="random", seed=3)
        b = run_tune(spec, tmp_path / "b", engine, budget=5, method="random", seed=3)
        with pytest.raises(ParameterError, match="budget"):
            run_tune(spec, tmp_path / "c", engine, budget=0)
    assert [t.cost for t in a.trials] == [t.cost for t in b.trials]
    assert (tmp_path / "a" / "trials.csv").read_text() != ""
    costs = [t.cost for t in a.trials]
    assert len(costs) == 6
    assert a.best.cost == min(c for c in costs if np.isfinite(c))


def test_at_1_khz_a_candidate_amplifies_rounding_and_at_2_khz_it_does_not() -> None:
    """Compiled vs Pinocchio plant: at 1 kHz the first candidate's runs part, at 2 kHz agree."""
    tool: Any = load_tool("numbers_tuning")
    printed_runs = tool.drift((1.0,) * 4, 1e-3)
    rate = tool.loop_rate(printed_runs[0])  # experiments.md: 2298 1/s, × dt 2.3 at 1 kHz
    assert rate * 1e-3 > 2.0 > rate * 5e-4
    printed = tool.window_drift(*printed_runs)
    assert max(dq for dq, _ in printed) < 1e-10  # experiments.md: at most 6e-12 rad
    a, b = tool.drift(tool.FIRST_CANDIDATE, 1e-3)
    coarse = tool.window_drift(a, b)
    assert coarse[0][0] < 1e-8  # experiments.md: 1e-9 rad in the first half second...
    assert coarse[-1][0] > 1e-8  # ...and 1e-7 rad in the last second
    assert coarse[-1][1] > 1e-6  # experiments.md: 4e-5 on the estimate
    # experiments.md: the costs differ in the fifth digit (0.20528 and 0.20527)
    assert abs(a.metrics.param_error - b.metrics.param_error) > 1e-5 * b.metrics.param_error
    a, b = tool.drift(tool.FIRST_CANDIDATE, 5e-4)
    fine = tool.window_drift(a, b)
    assert max(dq for dq, _ in fine) < 1e-12  # experiments.md: 2e-16 rad
    assert max(dtheta for _, dtheta in fine) < 1e-12
    assert abs(a.metrics.param_error - b.metrics.param_error) < 1e-12 * b.metrics.param_error
