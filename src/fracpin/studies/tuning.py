r"""Gain tuning: CMA-ES (or a seeded random search) over an experiment file's ``[tune]`` space.

The paper tuned its Γ "by a metaheuristic algorithm"; :func:`run_tune` does
the same for any experiment: it minimises the experiment's ``objective``
(a metric of :class:`~fracpin.studies.experiment_run.RunRecord`, or a
weighted sum of them) over the :class:`~fracpin.studies.search_space.SearchSpace`
of the file's ``[tune]`` table, ``budget`` closed-loop runs in all, with each
generation's candidates run together on the Dask workers (batch ask/tell).

Engines:

- ``"cmaes"``: CMA-ES of the ``cmaes`` package in the unit cube (bounds
  enforced by the package), started at the file's own values with step
  ``sigma`` = 0.25 and its default population :math:`4 + \lfloor 3\ln d\rfloor`;
  a run that fails (diverges) gets the cost :data:`FAILED_COST` (CMA-ES uses
  ranks only); the last generation may be cut short by the budget, and is
  then evaluated but not told;
- ``"random"``: uniform samples of the unit cube from a seeded generator,
  in batches of the same size: the baseline any metaheuristic must beat.

Outputs in the folder: ``trials.csv`` (trial 0 is the file's own values, the
baseline; then one row per evaluation: generation, coordinates, metrics,
cost, wall time, status), ``best.toml`` (the complete experiment with the
best values, runnable by ``fracpin simulate --config``), ``summary.json``
(``baseline_cost``, ``best_cost``, ``best``, ``trials``, ``engine``,
``workers``, ...).
"""

from __future__ import annotations

import csv
import io
import math
import pathlib
import time
from dataclasses import dataclass, field
from typing import Any

import cmaes
import numpy as np

from ..errors import ParameterError
from ..files import write_json, write_text
from ..types import FloatArray
from ..validation import check_choice
from .engine import Engine, RunProgress, run_batch
from .experiment_file import OBJECTIVES, ExperimentFile
from .experiment_run import RunRecord, build_setup
from .search_space import SearchSpace

__all__ = ["ENGINES", "FAILED_COST", "Trial", "TuneOutcome", "own_values", "run_tune"]

ENGINES = ("cmaes", "random")

#: Cost told to CMA-ES for a failed run (only the ranking matters).
FAILED_COST = 1e12

#: Initial step of CMA-ES in the unit cube.
SIGMA0 = 0.25


@dataclass(frozen=True)
class Trial:
    """One evaluation.

    Attributes:
        index: Trial number (0: the file's own values).
        generation: Batch it ran in (0 for the baseline).
        u: Unit coordinates.
        coordinates: Coordinate name -> value or factor.
        values: ExperimentConfig key -> value.
        record: Its metrics and status.
        cost: The objective (NaN if the run failed).
    """

    index: int
    generation: int
    u: FloatArray
    coordinates: dict[str, float]
    values: dict[str, Any]
    record: RunRecord
    cost: float


@dataclass
class TuneOutcome:
    """What a tuning run did.

    Attributes:
        space: The search space.
        trials: Every evaluation, baseline first.
        engine: ``"cmaes"`` or ``"random"``.
        complete: False if Ctrl-C stopped it.
        files: Files written.
    """

    space: SearchSpace
    trials: list[Trial]
    engine: str
    complete: bool
    files: list[pathlib.Path] = field(default_factory=list)

    @property
    def baseline(self) -> Trial:
        """Trial 0: the file's own values."""
        return self.trials[0]

    @property
    def best(self) -> Trial:
        """The trial of lowest cost (the baseline if nothing beat it)."""
        finite = [t for t in self.trials if math.isfinite(t.cost)]
        return min(finite, key=lambda t: (t.cost, t.index)) if finite else self.trials[0]


def own_values(spec: ExperimentFile) -> dict[str, Any]:
    """The base experiment's resolved gains (for keys the file leaves at their default).

    The set-up is built once (for an optimised excitation, that optimisation
    runs here once): ``Gamma`` (diagonal of the controller's Γ), ``Lambda``,
    ``KD`` (matrices) and ``lam_f``.
    """
    setup = build_setup(spec.experiment)
    ctrl = setup.controller
    Gamma = np.asarray(ctrl.Gamma, dtype=float)
    return {
        "Gamma": np.diag(Gamma) if np.allclose(Gamma, np.diag(np.diag(Gamma))) else Gamma,
        "Lambda": np.asarray(ctrl.Lambda, dtype=float),
        "KD": np.asarray(ctrl.KD, dtype=float),
        "lam_f": float(ctrl.lam_f),
    }


class _Random:
    def __init__(self, dim: int, seed: int, batch: int) -> None:
        self.rng = np.random.default_rng(seed)
        self.dim, self.population_size = dim, batch

    def ask(self) -> FloatArray:
        return self.rng.uniform(0.0, 1.0, self.dim)

    def tell(self, solutions: list[tuple[FloatArray, float]]) -> None:
        del solutions


def _optimizer(engine: str, space: SearchSpace, seed: int) -> Any:
    cma = cmaes.CMA(
        mean=np.clip(space.start(), 0.0, 1.0),
        sigma=SIGMA0,
        bounds=np.tile([0.0, 1.0], (space.dim, 1)),
        seed=seed,
    )
    return cma if engine == "cmaes" else _Random(space.dim, seed, cma.population_size)


def run_tune(
    spec: ExperimentFile,
    out: str | pathlib.Path,
    engine: Engine,
    budget: int,
    method: str = "cmaes",
    seed: int = 0,
    progress: bool | None = None,
    own: dict[str, Any] | None = None,
) -> TuneOutcome:
    """Tune ``spec``'s ``[tune]`` space for its objective, ``budget`` runs, on ``engine``.

    Args:
        spec: The experiment file (its ``[tune]`` table and ``objective``).
        out: Output folder (created).
        engine: From :func:`~fracpin.studies.engine.open_engine`.
        budget: Number of evaluations besides the baseline (>= 1).
        method: ``"cmaes"`` or ``"random"``.
        seed: Seed of the optimiser.
        progress: Progress line on stderr (``None``: when stderr is a terminal).
        own: Resolved default gains (:func:`own_values`; computed if None).

    Returns:
        The outcome; the files are written after every generation.

    Raises:
        ExperimentFileError: A bad ``[tune]`` table.
        ParameterError: A bad budget or method.
    """
    start = time.perf_counter()
    if isinstance(budget, bool) or not isinstance(budget, int) or budget < 1:
        raise ParameterError(
            f"budget must be an integer >= 1, got {budget!r}", name="budget", value=budget
        )
    check_choice(method, ENGINES, "engine")
    space = SearchSpace(spec.tune, spec.experiment, own_values(spec) if own is None else own)
    weights = spec.experiment.weights
    out = pathlib.Path(out)
    out.mkdir(parents=True, exist_ok=True)
    optimizer = _optimizer(method, space, seed)
    trials: list[Trial] = []
    bar = RunProgress(budget + 1, progress, "trials")
    outcome = TuneOutcome(space, trials, method, True)
    generation = 0
    pending = [space.start()]  # the baseline runs with the first generation
    baseline = space.baseline()
    try:
        while len(trials) < budget + 1:
            generation += 1
            n = min(optimizer.population_size, budget + 1 - len(trials) - len(pending))
            asked = [optimizer.ask() for _ in range(n)]
            batch = pending + asked
            gen = [0] * len(pending) + [generation] * n
            pending = []
            records: dict[int, RunRecord] = {}
            points = [baseline if g == 0 else (space.values(u), space.coordinates(u))
                      for u, g in zip(batch, gen, strict=True)]  # fmt: skip
            payloads = [spec.experiment.replace(**values).to_dict() for values, _ in points]
            finished = run_batch(engine, payloads, records.__setitem__, bar)
            for i, u in enumerate(batch):
                if i in records:
                    record = records[i]
                    values, coordinates = points[i]
                    trials.append(
                        Trial(len(trials), gen[i], u, coordinates, values, record,
                              record.cost(weights))
                    )  # fmt: skip
            if not finished:
                outcome.complete = False
                break
            outcome.files = _write(
                outcome, spec, out, engine, budget, seed, time.perf_counter() - start
            )
            if n == optimizer.population_size:
                told = [
                    (t.u, t.cost if math.isfinite(t.cost) else FAILED_COST) for t in trials[-n:]
                ]
                optimizer.tell(told)
    finally:
        bar.close()
        if trials:
            outcome.files = _write(
                outcome, spec, out, engine, budget, seed, time.perf_counter() - start
            )
    return outcome


def _write(
    outcome: TuneOutcome,
    spec: ExperimentFile,
    out: pathlib.Path,
    engine: Engine,
    budget: int,
    seed: int,
    wall: float,
) -> list[pathlib.Path]:
    space = outcome.space
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(["trial", "generation", *space.names, *OBJECTIVES, "cost", "wall_s", "status"])
    for t in outcome.trials:
        r = t.record
        writer.writerow(
            [t.index, t.generation, *(repr(t.coordinates[n]) for n in space.names),
             *(repr(getattr(r, m)) for m in OBJECTIVES), repr(t.cost), repr(r.wall_s), r.status]
        )  # fmt: skip
    best = outcome.best
    best_experiment = spec.experiment.replace(**best.values)
    summary = {
        "baseline_cost": _finite(outcome.baseline.cost),
        "best_cost": _finite(best.cost),
        "best": best.values,
        "best_trial": best.index,
        "trials": len(outcome.trials) - 1,
        "budget": budget,
        "engine": outcome.engine,
        "seed": seed,
        "workers": engine.workers,
        "scheduler": engine.kind,
        "objective": spec.experiment.weights,
        "space": [{"name": d.name, "low": d.low, "high": d.high, "log": d.log} for d in space.dims],
        "baseline": outcome.baseline.record.to_dict(),
        "best_record": best.record.to_dict(),
        "complete": outcome.complete,
        "wall_s": wall,
        "file": str(spec.path) if spec.path else None,
    }
    files = [out / "trials.csv", out / "best.toml", out / "summary.json"]
    header = (
        f"Best of {len(outcome.trials) - 1} trials ({outcome.engine})"
        f" of {spec.path or 'an experiment'}"
        f": cost {summary['best_cost']} (the file's own values: {summary['baseline_cost']})\n"
        f"Run it: fracpin simulate --config {files[1]}"
    )
    write_text(files[0], buffer.getvalue())
    write_text(files[1], best_experiment.to_toml(header))
    write_json(files[2], summary)
    return files


def _finite(value: float) -> float | None:
    return value if math.isfinite(value) else None
