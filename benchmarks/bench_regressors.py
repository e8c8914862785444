"""Time fracpin's regressors against Pinocchio's own calls.

Prints, for each robot, microseconds per call of ``pin.rnea``,
``pin.computeJointTorqueRegressor`` and each :class:`fracpin.Regressor`
method, and each one's ratio to one ``computeJointTorqueRegressor`` call
(targets: ``slotine_li`` <= 4, ``momentum`` and ``beta`` <= 2). ``torque`` is
Pinocchio's call; ``slotine_li``, ``momentum`` and ``beta`` are compiled
passes (``slotine_li`` returns a copy, ``slotine_li_trusted``, the controllers'
call, the regressor's own buffer). All numbers come from the same run,
interleaved, best of several repeats.

Run: ``.venv/bin/python benchmarks/bench_regressors.py [--number N]``
"""

from __future__ import annotations

import argparse
import os
import timeit
from collections.abc import Callable

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # small matrices: threads only add noise

import numpy as np
import pinocchio as pin

import fracpin as fp

ROBOTS = ("planar_2link", "ur5", "panda")
TARGETS = {"slotine_li": 4.0, "momentum": 2.0, "beta": 2.0}


def best_time(function: Callable[[], object], number: int, repeat: int) -> float:
    """Return the best time per call over ``repeat`` runs of ``number`` calls [µs]."""
    return min(timeit.repeat(function, number=number, repeat=repeat)) / number * 1e6


def bench_robot(name: str, number: int, repeat: int) -> dict[str, float]:
    """Return µs per call of each function for one robot."""
    robot = fp.load_robot(name)
    reg = fp.Regressor(robot)
    model = robot.model
    data = model.createData()
    rng = np.random.default_rng(0)
    q = robot.random_configuration(rng)
    v, vr, ar = rng.standard_normal((3, robot.nv))
    calls: dict[str, Callable[[], object]] = {
        "pin.rnea": lambda: pin.rnea(model, data, q, v, ar),
        "pin.computeJointTorqueRegressor": lambda: pin.computeJointTorqueRegressor(
            model, data, q, v, ar
        ),
        "torque": lambda: reg.torque(q, v, ar),
        "slotine_li": lambda: reg.slotine_li(q, v, vr, ar),
        "slotine_li_trusted": lambda: reg.slotine_li_trusted(q, v, vr, ar),
        "momentum": lambda: reg.momentum(q, v),
        "beta": lambda: reg.beta(q, v),
        "momentum_beta": lambda: reg.momentum_beta(q, v),
    }
    times = {key: float("inf") for key in calls}
    for _ in range(repeat):  # interleave so that machine load hits all alike
        for key, function in calls.items():
            times[key] = min(times[key], best_time(function, number, 1))
    return times


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--number", type=int, default=2000, help="calls per timing")
    parser.add_argument("--repeat", type=int, default=7, help="timings per function")
    args = parser.parse_args()
    print(f"{'robot':<14}{'call':<34}{'µs/call':>10}{'ratio':>8}{'target':>8}")
    for name in ROBOTS:
        times = bench_robot(name, args.number, args.repeat)
        unit = times["pin.computeJointTorqueRegressor"]
        for key, value in times.items():
            target = TARGETS.get(key)
            mark = f"{target:.0f}" if target else ""
            print(f"{name:<14}{key:<34}{value:>10.2f}{value / unit:>8.2f}{mark:>8}")


if __name__ == "__main__":
    main()
