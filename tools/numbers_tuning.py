"""Why the paper's tuning depends on the plant engine: candidates whose runs amplify rounding.

``fracpin tune examples/tune_paper.toml`` ends at different gains on
Pinocchio's plant and on fracpin's compiled one, although the two agree to
~1e-14 a step. This runs the file's own Γ and the search's first candidate
(Γ scaled by the factors of row 1 of its ``trials.csv``, CMA-ES seed 0) on
both engines and prints how far apart their joint angles and estimates drift:
for the printed Γ they stay at rounding, for the candidate they grow
exponentially, so its cost (the parameter error over the last second) is
known to a few digits only, and CMA-ES ranks such candidates differently on
the two plants.

Run:  python tools/numbers_tuning.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fracpin import paper
from fracpin.studies.experiment_file import read_experiment_file
from fracpin.studies.experiment_run import ExperimentRun, run_experiment

FILE = Path(__file__).resolve().parents[1] / "examples" / "tune_paper.toml"
#: Row 1 of the search's trials.csv: its first CMA-ES candidate (seed 0).
FIRST_CANDIDATE = (8.939169174913356, 1.4193639503222624, 3.5878067361971686, 2.6127202374616805)
#: The windows [s] over which the drift is the largest difference.
WINDOWS = ((0.0, 0.5), (0.5, 1.0), (1.0, 2.0), (2.0, 3.0))


def drift(scales: tuple[float, ...]) -> tuple[ExperimentRun, ExperimentRun]:
    """The file's experiment with Γ scaled by ``scales``, on the compiled and Pinocchio plants."""
    experiment = read_experiment_file(FILE).experiment
    gamma = [float(g) for g in np.diag(paper.GAMMA) * np.asarray(scales)]
    runs = [run_experiment(experiment.replace(Gamma=gamma, plant=plant))
            for plant in ("compiled", "pinocchio")]  # fmt: skip
    return runs[0], runs[1]


def window_drift(a: ExperimentRun, b: ExperimentRun) -> list[tuple[float, float]]:
    """Per window: max |Δq| [rad] and max |Δθ̂| / max |θ̂| between the two runs."""
    ra, rb = a.result, b.result
    dq = np.abs(ra.q - rb.q).max(axis=1)
    dtheta = np.abs(ra.theta - rb.theta).max(axis=1) / np.abs(rb.theta).max()
    rows = []
    for start, end in WINDOWS:
        inside = (ra.t >= start) & (ra.t <= end)
        rows.append((float(dq[inside].max()), float(dtheta[inside].max())))
    return rows


def table() -> list[str]:
    """The drift of each Γ's runs window by window, and their costs on each plant."""
    lines = [
        "| Γ | window [s] | max abs(Δq) [rad] | max abs(Δθ̂) / max abs(θ̂) |"
        " cost, compiled | cost, Pinocchio |",
        "|---|---|---|---|---|---|",
    ]
    for name, scales in (("printed", (1.0,) * 4), ("first candidate", FIRST_CANDIDATE)):
        a, b = drift(scales)
        costs = f"{a.metrics.param_error:.6g} | {b.metrics.param_error:.6g}"
        for (start, end), (dq, dtheta) in zip(WINDOWS, window_drift(a, b), strict=True):
            lines.append(f"| {name} | {start:g}–{end:g} | {dq:.0e} | {dtheta:.0e} | {costs} |")
    return lines


if __name__ == "__main__":
    print("\n".join(table()))
