"""Sweep throughput on Dask: a 16-run sweep of the paper's case with 1 and 2 workers.

Prints one table: wall time of the same 16 runs (the paper's case, constant
gain, orders 1, 0.9, 0.7, 0.5 x four Γ scales, ``--duration`` s at
``--dt``) as a bare in-process loop, then on a local Dask cluster of 1 and
of 2 worker processes (cluster start-up timed apart), the speed-up of 2
workers over 1 (expect >= 1.7 on 2 idle cores), and the engine's overhead
per run against the bare loop. Every sweep's numbers are checked equal to
the bare loop's.

Run: ``python benchmarks/bench_sweep.py [--duration 1.0] [--dt 1e-3]``.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from fracpin.studies.engine import open_engine
from fracpin.studies.experiment_file import parse_experiment_file
from fracpin.studies.experiment_run import run_record
from fracpin.studies.sweep import plan_sweep, run_sweep

FILE = """[experiment]
trajectory = "paper"
gain = "constant"
duration = {duration}
dt = {dt}

[sweep]
alpha = [1.0, 0.9, 0.7, 0.5]
Gamma = [1.0, 0.1, 0.01, 0.001]
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=1.0, help="simulated time a run [s]")
    parser.add_argument("--dt", type=float, default=1e-3, help="control period [s]")
    args = parser.parse_args()
    spec = parse_experiment_file(FILE.format(duration=args.duration, dt=args.dt))
    runs = plan_sweep(spec)

    start = time.perf_counter()
    bare = [run_record(run.experiment.to_dict()) for run in runs]
    t_bare = time.perf_counter() - start

    rows = [("bare loop (in-process)", 0.0, t_bare)]
    walls = {}
    with tempfile.TemporaryDirectory() as tmp:
        for workers in (1, 2):
            start = time.perf_counter()
            with open_engine(workers=workers) as engine:
                ready = time.perf_counter()
                outcome = run_sweep(spec, Path(tmp) / f"w{workers}", engine, progress=False)
                walls[workers] = time.perf_counter() - ready
            startup = ready - start
            rows.append((f"Dask, {workers} worker{'s' * (workers > 1)}", startup, walls[workers]))
            for i, record in enumerate(bare):
                got = outcome.records[i]
                assert (got.param_error, got.status) == (record.param_error, record.status), i
    print(f"16-run sweep of the paper's case ({args.duration:g} s at dt = {args.dt:g} s a run)")
    print(f"{'engine':<26}{'start-up [s]':>14}{'16 runs [s]':>14}{'per run [s]':>14}")
    for name, startup, wall in rows:
        print(f"{name:<26}{startup:>14.2f}{wall:>14.2f}{wall / len(runs):>14.3f}")
    print(f"speed-up, 2 workers over 1: {walls[1] / walls[2]:.2f} (expect >= 1.7 on 2 idle cores)")
    overhead = (walls[1] - t_bare) / len(runs)
    print(f"engine overhead per run (1 worker vs bare loop): {1e3 * overhead:.1f} ms")


if __name__ == "__main__":
    main()
