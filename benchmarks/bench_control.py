"""Cost of one controller update against the Pinocchio calls it has to make.

For the 2-link arm, UR5 and Panda with base parameters, and for one order
and a bank of three, prints the microseconds per ``update`` of the composite
controller (least-squares gain) and two floors:

- ``pin floor``: the stock Pinocchio calls behind the regressors an update
  needs (see :func:`pinocchio_floor`: the two torque regressors of the
  Slotine–Li regressor, and the per-body calls, momentum and gravity
  regressors behind ``momentum`` and ``beta``), the reference of issue 16;
- ``SL pin``: the two torque-regressor calls of Pinocchio's Slotine–Li
  regressor (its polarisation), part of the pin floor.

The update itself makes none of these calls: the Slotine–Li, momentum and
``beta`` regressors all come from compiled passes over the bodies
(:mod:`fracpin.regressors.slotine_li_kernel`,
:mod:`fracpin.regressors.momentum_kernel`), so the floor is the cost of the
Pinocchio route, not a bound. Then the ratio update / pin floor, a profile of
one update of Panda with the bank of 3 (each stage timed alone on a copy of
the controller in the same state), and the wall time per simulated second of
the paper's case
(dt = 2e-4 s, the bank of 3, plant included). All numbers are the best of
several repeats of the process CPU time (``time.process_time``, so time spent
descheduled on a loaded machine is not counted), in one run, so ratios are
comparable; the paper's case is wall time.

``--engines`` prints instead the plant's own cost with each engine of
``fp.plants.PinocchioPlant`` (µs per step, frictionless and with friction and
armature) and the paper's case with each plant (the robot itself as
``RK4Plant``, ``engine="pinocchio"``, ``engine="compiled"``), with a controller
that returns zeros and with the composite one.

Run: ``.venv/bin/python benchmarks/bench_control.py [--quick] [--engines]``
"""

from __future__ import annotations

import argparse
import copy
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

import fracpin as fp

DT = 2e-4
REPEATS = 5
ROBOTS = ("planar_2link", "ur5", "panda")
BANKS: dict[str, list[float]] = {"1 order": [0.7], "3 orders": [1.0, 0.7, 0.5]}


def best_time(function: Callable[[], object], calls: int) -> float:
    """Best mean time of one call over short batches, ``REPEATS * calls`` calls in all [us].

    Batches of ``calls // 10`` (at least 20) calls: on a shared machine the
    shortest batches are the likeliest to run undisturbed, and the best of
    many is the cost of the call itself.
    """
    batch = max(20, calls // 10)
    best = np.inf
    for _ in range(REPEATS * max(1, calls // batch)):
        start = time.process_time()
        for _ in range(batch):
            function()
        best = min(best, (time.process_time() - start) / batch)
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


def slotine_li_floor(robot: fp.Robot, q: np.ndarray, v: np.ndarray) -> Callable[[], None]:
    """The two torque-regressor calls of Pinocchio's Slotine–Li regressor (the compiled pass's)."""
    model, data = robot.model, robot.model.createData()
    z = np.zeros(robot.nv)

    def calls() -> None:
        pin.computeJointTorqueRegressor(model, data, q, v, v)
        pin.computeJointTorqueRegressor(model, data, q, v, z)

    return calls


def regressor_calls(robot: fp.Robot, q: np.ndarray, v: np.ndarray) -> Callable[[], None]:
    """The same regressors through fracpin.Regressor."""
    reg = fp.Regressor(robot)

    def calls() -> None:
        reg.slotine_li(q, v, v, v)
        reg.momentum_beta(q, v)

    return calls


def _controller(robot: fp.Robot, alphas: list[float]) -> fp.CompositeAdaptiveController:
    return fp.CompositeAdaptiveController(
        robot, 20.0, 50.0, 1.0, 120.0, alphas=alphas, dt=DT, gain="least_squares"
    )


def controller_update(
    robot: fp.Robot,
    alphas: list[float],
    controller: fp.CompositeAdaptiveController | None = None,
) -> Callable[[], None]:
    """One composite update along a slowly moving state (filters and estimate evolve).

    The states along the path are computed beforehand (the first version of
    this benchmark integrated the configuration inside the timed call, ~5 µs).
    """
    ctrl = _controller(robot, alphas) if controller is None else controller
    rng = np.random.default_rng(0)
    q0 = robot.random_configuration(rng)
    v = 0.3 * rng.standard_normal(robot.nv)
    zero = np.zeros(robot.nv)
    # the states, computed before: the timing is the update's alone
    path = [robot.integrate(q0, k * DT * v) for k in range(1000)]
    state = {"k": 0}

    def call() -> None:
        k = state["k"]
        state["k"] = k + 1
        ctrl.update(k * DT, path[k % 1000], v, q0, zero, zero)

    for _ in range(200):  # warm-up, filters out of rest
        call()
    return call


def profile(robot: fp.Robot, alphas: list[float], calls: int) -> list[tuple[str, float]]:
    """Microseconds of each stage of one update, each timed alone on a warmed-up copy."""
    ctrl = _controller(robot, alphas)
    update = controller_update(robot, alphas, ctrl)
    total = best_time(update, calls)
    rng = np.random.default_rng(0)
    q = robot.random_configuration(rng)
    v = 0.3 * rng.standard_normal(robot.nv)
    zero = np.zeros(robot.nv)
    work = copy.deepcopy(ctrl)
    ref = work.surface(q, v, q, zero, zero)
    Y = work.sl_regressor(ref)
    Yts = Y.T @ ref.s
    W_all, y_all = (a.copy() for a in work.filtered.update_trusted(ref.q, ref.v, zero))
    u = np.ascontiguousarray(work.filtered._input)
    out = np.zeros_like(work.filtered._output)
    theta = work.theta
    stages = [
        ("sliding surface, reference", lambda: work.surface(q, v, q, zero, zero)),
        ("Slotine-Li regressor (compiled) + gather", lambda: work.sl_regressor(ref)),
        (
            "momentum + beta regressors (compiled)",
            lambda: work.regressor.momentum_beta_trusted(ref.q, ref.v),
        ),
        ("filter bank step (compiled)", lambda: work.filtered.bank.step_trusted(u, out)),
        ("order selection", lambda: work.selector.update(0.0, W_all)),
        ("gain step (compiled)", lambda: work.adaptation.step(theta, Yts, W_all[0], y_all[0])),
    ]
    timed = [(name, best_time(function, calls)) for name, function in stages]
    timed.append(("projection, torque, diagnostics, glue", total - sum(t for _, t in timed)))
    timed.append(("total update", total))
    return timed


class ZeroTorque:
    """A controller that returns zeros (the loop and the plant alone)."""

    def __init__(self, nv: int) -> None:
        self.zero = np.zeros(nv)

    def update(self, *_: object) -> np.ndarray:
        """The zero torque."""
        return self.zero


def paper_wall_time(
    duration: float = 1.0, engine: str | None = None, zero_torque: bool = False
) -> tuple[float, float]:
    """Wall and CPU time per simulated second of the paper's case, bank of 3, dt = 2e-4 [s].

    Args:
        duration: Simulated time [s].
        engine: ``None``: the robot itself as plant (``RK4Plant``, the default
            of ``fp.simulate``); else ``fp.plants.PinocchioPlant(robot, engine=engine)``.
        zero_torque: A controller that returns zeros instead of the composite one.
    """
    robot = fp.load_robot("planar_2link")
    paper = fp.paper
    plant = None if engine is None else fp.plants.PinocchioPlant(robot, engine=engine)
    ctrl: object = (
        ZeroTorque(robot.nv)
        if zero_torque
        else fp.CompositeAdaptiveController(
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
    )
    traj = fp.trajectories.Cosine(paper.TRAJECTORY_AMPLITUDE, paper.TRAJECTORY_FREQUENCY)
    run = {"trajectory": traj, "dt": DT, "progress": False, "plant": plant}
    fp.simulate(robot, ctrl, duration=0.01, **run)  # type: ignore[arg-type]  # warm-up
    start, cpu = time.perf_counter(), time.process_time()
    fp.simulate(robot, ctrl, duration=duration, **run)  # type: ignore[arg-type]
    return (time.perf_counter() - start) / duration, (time.process_time() - cpu) / duration


def plant_step(robot: fp.Robot, engine: str, friction: bool) -> Callable[[], None]:
    """One ``PinocchioPlant.step`` of one RK4 step (dt = 2e-4 s) from a random state."""
    extra = {"viscous": 0.5, "coulomb": 0.3, "armature": 0.05} if friction else {}
    plant = fp.plants.PinocchioPlant(robot, engine=engine, **extra)  # type: ignore[arg-type]
    rng = np.random.default_rng(2)
    plant.reset(robot.random_configuration(rng), 0.1 * rng.standard_normal(robot.nv))
    tau = 0.1 * rng.standard_normal(robot.nv)

    def call() -> None:
        plant.step(tau, DT)

    return call


def print_engines(calls: int, duration: float) -> None:
    """µs per plant step and the paper's case (best of 3 runs), with each plant engine."""
    header = f"{'plant step us':<24} {'pinocchio':>10} {'compiled':>10} {'ratio':>7}"
    print(f"\n{header}\n{'-' * len(header)}")
    for name in ROBOTS:
        robot = fp.load_robot(name)
        for friction in (False, True):
            pinocchio, compiled = (
                best_time(plant_step(robot, engine, friction), calls)
                for engine in ("pinocchio", "compiled")
            )
            label = f"{name}{' +friction' if friction else ''}"
            print(f"{label:<24} {pinocchio:>10.2f} {compiled:>10.2f} {pinocchio / compiled:>7.2f}")
    print(f"\npaper case, dt = {DT:g} s: s of wall (CPU) time per simulated second")
    for plant in (None, "pinocchio", "compiled"):
        label = "robot (RK4Plant)" if plant is None else f"PinocchioPlant {plant}"
        cells = [  # the best of 3 runs: the machine is shared
            min(paper_wall_time(duration, plant, zero_torque=zero) for _ in range(3))
            for zero in (True, False)
        ]
        print(
            f"  {label:<26} zero torque {cells[0][0]:.3f} ({cells[0][1]:.3f})"
            f"   composite {cells[1][0]:.3f} ({cells[1][1]:.3f})"
        )


def main() -> None:
    """Print the table, the profile and the paper's case."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer calls per timing")
    parser.add_argument(
        "--table-only", action="store_true", help="the table alone (also runs on older fracpin)"
    )
    parser.add_argument(
        "--engines", action="store_true", help="only the plant engines: plant steps, paper case"
    )
    args = parser.parse_args()
    calls = 300 if args.quick else 2000
    if args.engines:
        print_engines(calls * 5, 0.2 if args.quick else 1.0)
        return
    header = (
        f"{'robot':<13} {'dim':>4} {'orders':<9} {'update us':>10} {'pin floor us':>13}"
        f" {'SL pin us':>12} {'update/floor':>13}"
    )
    print(header)
    print("-" * len(header))
    for name in ROBOTS:
        robot = fp.load_robot(name)
        rng = np.random.default_rng(1)
        q = robot.random_configuration(rng)
        v = rng.standard_normal(robot.nv)
        floor = best_time(pinocchio_floor(robot, q, v), calls)
        sl_floor = best_time(slotine_li_floor(robot, q, v), calls)
        dim = fp.BaseParameters(robot).dim
        for label, alphas in BANKS.items():
            update = best_time(controller_update(robot, alphas), calls // 2)
            print(
                f"{name:<13} {dim:>4} {label:<9} {update:>10.1f} {floor:>13.1f}"
                f" {sl_floor:>12.1f} {update / floor:>13.2f}"
            )
    if args.table_only:
        return
    print("\nprofile: panda, 3 orders, least squares (us)")
    stages = profile(fp.load_robot("panda"), BANKS["3 orders"], calls // 2)
    for stage, us in stages:
        print(f"  {stage:<42} {us:>7.1f}")
    total = stages[-1][1]
    regressors = stages[1][1] + stages[2][1]
    print(
        f"  what limits it: no Pinocchio call is left; the compiled regressors are"
        f" {regressors / total:.0%} of the update, the rest is Python glue around compiled"
        " kernels and the gain's factorisation"
    )
    duration = 0.2 if args.quick else 1.0
    print(f"\npaper case (bank of 3, dt = {DT:g} s, plant included), per simulated second:")
    plants = (
        (None, "the robot as plant (pin.aba, the loop in Python)"),
        ("compiled", "PinocchioPlant(engine='compiled'): the loop compiled"),
    )
    for engine, what in plants:
        wall, cpu = paper_wall_time(duration, engine)
        print(f"  {what:<55} {wall:.3f} s of wall time ({cpu:.3f} s of CPU time)")


if __name__ == "__main__":
    main()
