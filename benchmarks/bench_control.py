"""Cost of one controller update against the Pinocchio calls it has to make.

For the 2-link arm, UR5 and Panda with base parameters, and for one order
and a bank of three, prints the microseconds per ``update`` of the composite
controller (least-squares gain), the floor of the Pinocchio calls behind the
regressors it needs each step (see :func:`pinocchio_floor`), the same
regressors through :class:`fracpin.Regressor`, and
the ratio update / floor. All numbers are the best of several repeats of
the process CPU time (``time.process_time``, so time spent descheduled on a
loaded machine is not counted), in one run, so ratios are comparable. Last, the wall
time per simulated second of the paper's case (dt = 2e-4 s, the bank of 3).

Run: ``.venv/bin/python benchmarks/bench_control.py``
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

import fracpin as fp
from fracpin.studies import paper

DT = 2e-4
REPEATS = 5
ROBOTS = ("planar_2link", "ur5", "panda")
BANKS: dict[str, list[float]] = {"1 order": [0.7], "3 orders": [1.0, 0.7, 0.5]}


def best_time(function: Callable[[], object], calls: int) -> float:
    """Best time of one call over REPEATS batches of ``calls`` [us]."""
    best = np.inf
    for _ in range(REPEATS):
        start = time.process_time()
        for _ in range(calls):
            function()
        best = min(best, (time.process_time() - start) / calls)
    return best * 1e6


def pinocchio_floor(robot: fp.Robot, q: np.ndarray, v: np.ndarray) -> Callable[[], None]:
    """The raw Pinocchio calls behind ``slotine_li`` and ``momentum_beta``, once each.

    Slotine–Li: two torque regressors (polarisation); momentum and beta: the
    forward-kinematics derivatives, one velocity derivative and one body
    regressor per body, the momentum regressor and the gravity regressor.
    """
    model, data = robot.model, robot.model.createData()
    z = np.zeros(robot.nv)
    bodies = range(1, model.njoints)

    def calls() -> None:
        pin.computeJointTorqueRegressor(model, data, q, v, v)
        pin.computeJointTorqueRegressor(model, data, q, v, z)
        pin.computeForwardKinematicsDerivatives(model, data, q, v, z)
        for body in bodies:
            pin.getJointVelocityDerivatives(model, data, body, pin.LOCAL)
        pin.computeJointTorqueRegressor(model, data, q, z, v)
        for body in bodies:
            pin.jointBodyRegressor(model, data, body)
        pin.computeJointTorqueRegressor(model, data, q, z, z)

    return calls


def regressor_calls(robot: fp.Robot, q: np.ndarray, v: np.ndarray) -> Callable[[], None]:
    """The same regressors through fracpin.Regressor."""
    reg = fp.Regressor(robot)

    def calls() -> None:
        reg.slotine_li(q, v, v, v)
        reg.momentum_beta(q, v)

    return calls


def controller_update(robot: fp.Robot, alphas: list[float]) -> Callable[[], None]:
    """One composite update along a slowly moving state (filters and estimate evolve)."""
    ctrl = fp.CompositeAdaptiveController(
        robot, 20.0, 50.0, 1.0, 120.0, alphas=alphas, dt=DT, gain="least_squares"
    )
    rng = np.random.default_rng(0)
    q0 = robot.random_configuration(rng)
    v = 0.3 * rng.standard_normal(robot.nv)
    zero = np.zeros(robot.nv)
    state = {"k": 0}

    def call() -> None:
        k = state["k"]
        state["k"] = k + 1
        q = robot.integrate(q0, (k % 1000) * DT * v)
        ctrl.update(k * DT, q, v, q0, zero, zero)

    for _ in range(200):  # warm-up, filters out of rest
        call()
    return call


def paper_wall_time(duration: float = 1.0) -> float:
    """Wall time per simulated second of the paper's case, bank of 3, dt = 2e-4 [s]."""
    robot = fp.load_robot("planar_2link")
    ctrl = fp.CompositeAdaptiveController(
        robot,
        paper.LAMBDA,
        paper.KD,
        paper.GAMMA,
        paper.LAM_F,
        alphas=[1.0, 0.7, 0.5],
        dt=DT,
        parametrization=paper.paper_parametrization(robot),
        theta0=paper.THETA0,
    )
    traj = fp.trajectories.Cosine(paper.TRAJECTORY_AMPLITUDE, paper.TRAJECTORY_FREQUENCY)
    start = time.perf_counter()
    fp.simulate(robot, ctrl, traj, duration=duration, dt=DT, progress=False)
    return (time.perf_counter() - start) / duration


def main() -> None:
    """Print the table."""
    header = (
        f"{'robot':<13} {'dim':>4} {'orders':<9} {'update us':>10} {'pin floor us':>13}"
        f" {'Regressor us':>13} {'update/floor':>13}"
    )
    print(header)
    print("-" * len(header))
    for name in ROBOTS:
        robot = fp.load_robot(name)
        rng = np.random.default_rng(1)
        q = robot.random_configuration(rng)
        v = rng.standard_normal(robot.nv)
        floor = best_time(pinocchio_floor(robot, q, v), 2000)
        through = best_time(regressor_calls(robot, q, v), 2000)
        dim = fp.BaseParameters(robot).dim
        for label, alphas in BANKS.items():
            update = best_time(controller_update(robot, alphas), 1000)
            print(
                f"{name:<13} {dim:>4} {label:<9} {update:>10.1f} {floor:>13.1f}"
                f" {through:>13.1f} {update / floor:>13.2f}"
            )
    wall = paper_wall_time()
    print(
        f"\npaper case (bank of 3, dt = {DT:g} s): {wall:.2f} s of wall time per simulated second"
    )


if __name__ == "__main__":
    main()
