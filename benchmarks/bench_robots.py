r"""Cost of one composite-controller update on every robot, against the Pinocchio floor.

For every robot that ``fracpin robots`` lists, and for the generated chain at
N = 2, 4, 8, 16, 32, prints: joints, base parameters, µs per
``CompositeAdaptiveController.update`` (base parameters, one order and a
bank of 3 orders), the floor (the Pinocchio calls an update has to make:
3 joint-torque regressors for the Slotine–Li regressor, 1 for the momentum
regressor, and for :math:`\beta = C^T v - g` one
``computeJointJacobiansTimeVariation``, one body regressor per body and one
gravity regressor), and the ratio update / floor (timed as in
``bench_control.py``, whose helpers it reuses: best process CPU time of 5
batches). Ends with a fit of the cost against N on the chain.

Run: ``.venv/bin/python benchmarks/bench_robots.py [--repeats 300] [--robots ur5,panda]``.
"""

from __future__ import annotations

import argparse
import pathlib
import sys
import warnings

import numpy as np

import fracpin as fp
from fracpin.cli.robots import loadable_robots
from fracpin.robots.chain import chain_robot

# Same timing method, floor and update loop as bench_control.py (run from this folder).
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from bench_control import best_time, controller_update, pinocchio_floor

CHAIN_SIZES = (2, 4, 8, 16, 32)


def timings(robot: fp.Robot, calls: int) -> tuple[float, float, float]:
    """µs per update with one order and with 3, and the Pinocchio floor (CPU time)."""
    rng = np.random.default_rng(0)
    q = robot.random_configuration(rng)
    v = 0.3 * rng.standard_normal(robot.nv)
    floor = best_time(pinocchio_floor(robot, q, v), calls)
    one = best_time(controller_update(robot, [0.7]), calls)
    three = best_time(controller_update(robot, [1.0, 0.7, 0.5]), calls)
    return one, three, floor


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=200, help="updates per timing round")
    parser.add_argument("--robots", help="comma-separated subset of robots (default: all)")
    parser.add_argument("--no-chain", action="store_true", help="skip the generated chains")
    args = parser.parse_args()

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        names = [r.name for r in loadable_robots()]
        if args.robots:
            names = [n for n in names if n in args.robots.split(",")]
        robots = [(name, fp.load_robot(name)) for name in names]
        if not args.no_chain:
            robots += [(f"chain_{n}", chain_robot(n)) for n in CHAIN_SIZES]

    header = (
        f"{'robot':<28} {'joints':>6} {'base':>5} {'1 order':>9} {'3 orders':>9}"
        f" {'floor':>8} {'ratio1':>7} {'ratio3':>7}"
    )
    print(
        "µs per CompositeAdaptiveController.update (base parameters, least-squares gain,"
        " dt = 2e-4 s; best CPU time of 5 batches)"
    )
    print(header)
    print("-" * len(header))
    chain_rows = []
    for name, robot in robots:
        one, three, floor = timings(robot, args.repeats)
        dim = fp.BaseParameters(robot).dim
        print(
            f"{name:<28} {robot.nv:>6} {dim:>5} {one:>9.1f} {three:>9.1f} {floor:>8.1f}"
            f" {one / floor:>7.2f} {three / floor:>7.2f}",
            flush=True,
        )
        if name.startswith("chain_"):
            chain_rows.append((robot.nv, dim, one, three, floor))
    if len(chain_rows) >= 2:
        n, dim, one, three, floor = (
            np.array(c, dtype=float) for c in zip(*chain_rows, strict=True)
        )
        print()
        print("growth on the chain (least-squares fit of log cost against log N):")
        for label, cost in (("1 order", one), ("3 orders", three), ("floor", floor)):
            slope = np.polyfit(np.log(n), np.log(cost), 1)[0]
            print(
                f"  {label:<9} ~ N^{slope:.2f}  ({cost[0]:.0f} µs at N={n[0]:.0f},"
                f" {cost[-1]:.0f} µs at N={n[-1]:.0f})"
            )
        slope = np.polyfit(np.log(n), np.log(dim), 1)[0]
        print(f"  base parameters ~ N^{slope:.2f} ({dim[0]:.0f} to {dim[-1]:.0f})")


if __name__ == "__main__":
    main()
