"""Issue 13's acceptance under sensor noise: UR5, q 1e-4 rad, v 1e-3 rad/s, 1 kHz, 20 s.

For α = 1, 0.8, 0.5 and the bank {1, 0.8, 0.5} (least-squares gain, wrong
model ±50 %, optimised excitation, :func:`fracpin.studies.experiment.prepare`)
prints the base-parameter error and the held-out torque error at 20 s, the
orders the bank used, and the three checks: bank within 1.25× of the best
single order's held-out error, α = 0.5 within 3× of α = 1, α = 1 at most
0.14 % (the error before the prefilter; goal 0.047 %).

Run: ``.venv/bin/python benchmarks/bench_orders_noise.py`` (four runs of about
30 CPU-seconds each on an idle machine; ``--no-prefilter`` for the previous filter).
"""

from __future__ import annotations

import sys

import numpy as np

import fracpin as fp
from fracpin.simulation.sensors import Sensor
from fracpin.studies.experiment import prepare, summarize

FILTERS = ([1.0], [0.8], [0.5], [1.0, 0.8, 0.5])


def run(alphas: list[float], prefilter: bool) -> dict[str, float | str]:
    """One 20 s noisy run: errors [%] and the bank's order shares."""
    robot = fp.load_robot("ur5")
    setup = prepare(robot, alphas=alphas, dt=1e-3, seed=0)
    if not prefilter:
        setup.controller.filtered.prefilter = None
    sensor = Sensor(noise_q=1e-4, noise_v=1e-3, seed=0)
    result = fp.simulate(
        setup.model, setup.controller, setup.trajectory, duration=20.0, dt=1e-3,
        plant=setup.plant, q0=setup.q0, progress=False, sensor=sensor,
    )  # fmt: skip
    summary = summarize(setup, result)
    orders, counts = np.unique(np.asarray(result.alpha), return_counts=True)
    share = ", ".join(
        f"{o:g}: {100 * c / counts.sum():.0f} %" for o, c in zip(orders, counts, strict=True)
    )
    return {
        "param": 100.0 * summary["parameter_error_final"],
        "held_out": 100.0 * summary["held_out_torque_error"],
        "share": share,
    }


def main(prefilter: bool) -> None:
    """Print the table and the checks."""
    rows = {tuple(a): run(a, prefilter) for a in FILTERS}
    print("| filter | base-parameter error | held-out torque error | orders used |")
    print("|---|---|---|---|")
    for alphas, row in rows.items():
        name = "bank" if len(alphas) > 1 else f"α = {alphas[0]:g}"
        print(f"| {name} | {row['param']:.4f} % | {row['held_out']:.4f} % | {row['share']} |")
    singles = [float(rows[(a,)]["held_out"]) for a in (1.0, 0.8, 0.5)]
    bank = float(rows[(1.0, 0.8, 0.5)]["held_out"])
    print(f"bank / best single held-out: {bank / min(singles):.2f} (<= 1.25)")
    ratio = float(rows[(0.5,)]["param"]) / float(rows[(1.0,)]["param"])
    print(f"alpha 0.5 / alpha 1 parameter error: {ratio:.2f} (<= 3)")
    print(f"alpha 1 parameter error: {float(rows[(1.0,)]['param']):.4f} % (<= 0.14 %)")


if __name__ == "__main__":
    main(prefilter="--no-prefilter" not in sys.argv[1:])
