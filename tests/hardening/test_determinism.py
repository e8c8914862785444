"""Long runs are deterministic: same inputs, bit-identical results, in this process or another.

The composite adaptive controller (bank of orders with online selection,
least-squares gain) on the paper's 2-link arm for 0.5 s at the paper's
dt = 2e-4 s (2,500 steps): two runs with fresh controllers, and a third run
in a fresh Python process (other hash seed, other memory layout) saved to a
result file, agree bit for bit on every array.
"""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np

import fracpin as fp
from fracpin.studies import paper

DURATION, DT = 0.5, 2e-4


def run() -> fp.SimulationResult:
    """The long-ish run: bank {1, 0.9, 0.7, 0.5}, least-squares gain, paper gains and trajectory."""
    robot = fp.load_robot("planar_2link")
    controller = fp.CompositeAdaptiveController(
        robot, paper.LAMBDA, paper.KD, paper.GAMMA, paper.LAM_F, alphas=[1.0, 0.9, 0.7, 0.5],
        dt=DT, gain="least_squares", parametrization=paper.paper_parametrization(robot),
        theta0=paper.THETA0, theta_true=paper.THETA_STAR,
    )  # fmt: skip
    trajectory = fp.trajectories.Cosine(paper.TRAJECTORY_AMPLITUDE, paper.TRAJECTORY_FREQUENCY)
    return fp.simulate(robot, controller, trajectory, DURATION, DT, q0=paper.Q0, progress=False)


def arrays(result: fp.SimulationResult) -> dict[str, np.ndarray]:
    """Every array of a result: its fields, then its extras."""
    out: dict[str, np.ndarray] = {}
    for f in dataclasses.fields(result):
        value: Any = getattr(result, f.name)
        if isinstance(value, np.ndarray):
            out[f.name] = value
    for key, value in result.extras.items():
        out[f"extras.{key}"] = np.asarray(value)
    return out


def assert_bit_identical(a: fp.SimulationResult, b: fp.SimulationResult) -> None:
    first, second = arrays(a), arrays(b)
    assert first.keys() == second.keys()
    for name in first:
        x, y = first[name], second[name]
        assert x.shape == y.shape, name
        assert x.dtype == y.dtype, name
        assert x.tobytes() == y.tobytes(), f"{name} differs: max |diff| {np.nanmax(np.abs(x - y))}"


def test_two_runs_in_one_process_are_bit_identical() -> None:
    """Two runs with fresh controllers give the same bytes in every array (2,500 steps)."""
    a, b = run(), run()
    assert a.complete
    assert b.complete
    assert a.nsteps >= round(DURATION / DT)
    assert np.abs(a.theta[-1] - a.theta[0]).max() > 0.1  # the estimate did move
    assert_bit_identical(a, b)


def test_run_in_another_process_is_bit_identical(tmp_path: Path) -> None:
    """A run in a fresh interpreter, saved and loaded, equals this process's run bit for bit."""
    path = tmp_path / "child.npz"
    code = (
        f"import sys; sys.path.insert(0, {str(Path(__file__).parent)!r});"
        "import test_determinism as m;"
        f"m.run().save({str(path)!r})"
    )
    env = {**os.environ, "PYTHONHASHSEED": "12345"}
    subprocess.run([sys.executable, "-c", code], check=True, env=env, timeout=300)
    here = run()
    there = fp.SimulationResult.load(path)
    assert_bit_identical(here, there)
    assert there.complete
