"""Cost of one controller update, and of a closed loop on each plant, in one run.

Table 1 — the composite update in a user's own loop (bank of three orders,
least squares, forgetting 2 [1/s], base parameters; then with viscous and
Coulomb friction and identified armature columns), on the 2-link arm, UR5 and
Panda, in microseconds, against two floors:

- ``issue floor``: five calls of Pinocchio's ``computeJointTorqueRegressor`` (the
  floor of issues 16 and 23);
- ``own floor``: the stock Pinocchio calls behind the regressors an update needs
  (the Slotine–Li regressor's two torque regressors, and the per-body calls,
  momentum and gravity regressors of the momentum and beta regressors); the
  update itself calls none of them (compiled passes).

Then the update with the friction and armature columns over the same update
without them, and a profile of Panda's update: each part's kernel timed alone
on its own record, and the Python call around the one compiled call.

Table 2 (``--engines``) — the closed loop on Pinocchio's plant and on the
compiled plant: the default experiment (``fracpin simulate``'s defaults: the
2-link arm, optimised excitation, least squares, forgetting 2, 1 kHz) and a
realistic one (viscous and Coulomb friction and armature identified, a
one-sample delay, sensor noise, on UR5), CPU seconds per simulated second and
their ratio (the set-up is built once and not timed).

All numbers are the best of several repeats of the process CPU time
(``time.process_time``), in one run, so ratios compare.

Run: ``.venv/bin/python benchmarks/bench_control.py [--quick] [--engines]``
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np
import pinocchio as pin

import fracpin as fp
from fracpin.controllers.composite_kernel import controller_step
from fracpin.controllers.gains.step import gain_step
from fracpin.controllers.order_selection import selector_update
from fracpin.regressors.filtered import filtered_step
from fracpin.regressors.regressor_record import momentum_beta_step, slotine_li_step
from fracpin.studies.experiment_file import ExperimentConfig
from fracpin.studies.experiment_run import build_setup, conditions_of

DT = 1e-3
REPEATS = 5
ROBOTS = ("planar_2link", "ur5", "panda")
ORDERS = [1.0, 0.7, 0.5]
CONFIGURATIONS: dict[str, dict[str, object]] = {
    "bank of 3": {},
    "+ friction, armature": {"friction": "viscous+coulomb", "armature": "identify"},
}


def best_time(function: Callable[[], object], calls: int) -> float:
    """Best mean time of one call over short batches, ``REPEATS * calls`` calls in all [us]."""
    batch = max(20, calls // 10)
    best = np.inf
    for _ in range(REPEATS * max(1, calls // batch)):
        start = time.process_time()
        for _ in range(batch):
            function()
        best = min(best, (time.process_time() - start) / batch)
    return best * 1e6


def issue_floor(robot: fp.Robot, q: np.ndarray, v: np.ndarray) -> Callable[[], None]:
    """Five ``computeJointTorqueRegressor`` calls: the floor of issues 16 and 23."""
    model, data = robot.model, robot.model.createData()

    def calls() -> None:
        for _ in range(5):
            pin.computeJointTorqueRegressor(model, data, q, v, v)

    return calls


def own_floor(robot: fp.Robot, q: np.ndarray, v: np.ndarray) -> Callable[[], None]:
    """The stock Pinocchio route of the Slotine–Li, momentum and beta regressors, once each."""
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


def controller(robot: fp.Robot, **options: object) -> fp.CompositeAdaptiveController:
    """The benchmark's composite controller: bank of 3, least squares, forgetting 2.

    K_D is 50 1/s times the mass matrix's diagonal at the neutral configuration: a loop the
    1 kHz sampling holds on every arm (a scalar 50 is past it at UR5's wrist). The guard is
    on with its defaults and raises (``on_unsafe="raise"``): the timed motion is one it
    accepts, so an objection stops the benchmark instead of timing the warning's path.
    """
    KD = 50.0 * np.diag(np.diag(robot.mass_matrix(robot.neutral())))
    return fp.CompositeAdaptiveController(
        robot, 20.0, KD, 1.0, 120.0, alphas=ORDERS, dt=DT, gain="least_squares",
        forgetting=2.0, **options,  # type: ignore[arg-type]
    )  # fmt: skip


def update_call(robot: fp.Robot, ctrl: fp.CompositeAdaptiveController) -> Callable[[], None]:
    """One update along a tracked periodic motion (computed beforehand), filters out of rest.

    The joints swing by 0.2 rad at 1 Hz about a random configuration; the desired motion
    leads the measured one by 0.01 rad, so ``s`` is small and every part does its work.
    """
    rng = np.random.default_rng(0)
    q0 = robot.random_configuration(rng)
    amplitude = 0.2 * np.sign(rng.standard_normal(robot.nv))
    omega = 2.0 * np.pi
    times = DT * np.arange(1000)
    paths = []
    for t in times:
        phase = amplitude * np.sin(omega * t)
        q = robot.integrate(q0, phase)
        paths.append((
            q, amplitude * omega * np.cos(omega * t), robot.integrate(q, np.full(robot.nv, 0.01)),
            -amplitude * omega**2 * np.sin(omega * t),
        ))  # fmt: skip
    state = {"k": 0}

    def call() -> None:
        k = state["k"]
        state["k"] = k + 1
        q, v, q_d, a_d = paths[k % 1000]
        ctrl.update(k * DT, q, v, q_d, v, a_d)

    for _ in range(300):
        call()
    return call


def profile(robot: fp.Robot, calls: int) -> list[tuple[str, float]]:
    """Microseconds of each part's kernel on its own record, and of the call around them."""
    ctrl = controller(robot)
    update = update_call(robot, ctrl)
    total = best_time(update, calls)
    rng = np.random.default_rng(0)
    q, v = robot.random_configuration(rng), 0.3 * rng.standard_normal(robot.nv)
    zero = np.zeros(robot.nv)
    reg, filt = ctrl.regressor.record, ctrl.filtered.record
    W_all, y_all = ctrl.filtered.update_trusted(q, v, zero)
    W, y = W_all[0].copy(), y_all[0].copy()
    theta, Yts, out = ctrl.theta, np.ones(ctrl.dim), np.zeros(ctrl.dim)
    record = ctrl.compiled_step(DT)
    selector, gain = ctrl.selector.record, ctrl.adaptation.record
    stages = [
        ("Slotine-Li regressor", lambda: slotine_li_step(reg, q, v, v, v)),
        ("momentum + beta regressors", lambda: momentum_beta_step(reg, q, v)),
        ("filtered regressor (3 orders)", lambda: filtered_step(filt, q, v, zero)),
        ("order selector", lambda: selector_update(selector, 1.0, W_all, y_all, theta)),
        ("gain law (least squares)", lambda: gain_step(gain, theta, Yts, W, y, out)),
        ("controller_step, one call", lambda: controller_step(record, 1.0, q, v, q, zero, zero)),
    ]
    timed = [(name, best_time(function, calls)) for name, function in stages]
    timed.append(("update() from Python", total))
    return timed


def print_updates(calls: int) -> None:
    """Table 1: the update against both floors, the friction ratio, Panda's profile."""
    header = (
        f"{'robot':<13} {'configuration':<22} {'dim':>4} {'update us':>10} {'issue floor':>12}"
        f" {'/issue':>7} {'own floor':>10} {'/own':>6}"
    )
    print(header)
    print("-" * len(header))
    ratios: dict[str, list[float]] = {}
    for name in ROBOTS:
        robot = fp.load_robot(name)
        rng = np.random.default_rng(1)
        q, v = robot.random_configuration(rng), rng.standard_normal(robot.nv)
        floors = [best_time(floor(robot, q, v), calls) for floor in (issue_floor, own_floor)]
        times = []
        for label, options in CONFIGURATIONS.items():
            ctrl = controller(robot, **options)
            update = best_time(update_call(robot, ctrl), calls)
            times.append(update)
            print(
                f"{name:<13} {label:<22} {ctrl.dim:>4} {update:>10.1f} {floors[0]:>12.1f}"
                f" {update / floors[0]:>7.2f} {floors[1]:>10.1f} {update / floors[1]:>6.2f}"
            )
        ratios[name] = times
    print("\nwith friction and armature columns / without (the same update otherwise):")
    for name, (plain, extended) in ratios.items():
        print(f"  {name:<13} {extended / plain:.2f}")
    print("\nprofile: panda, bank of 3, least squares, forgetting 2 (us; each kernel alone)")
    for stage, us in profile(fp.load_robot("panda"), calls):
        print(f"  {stage:<36} {us:>7.1f}")


def _loop_time(setup: object, plant: object, sensor: object, duration: float) -> float:
    """CPU seconds per simulated second of ``setup``'s loop on ``plant`` (best of 3)."""
    best = np.inf
    for _ in range(3):
        start = time.process_time()
        fp.simulate(
            setup.model, setup.controller, setup.trajectory, duration=duration,  # type: ignore[attr-defined]
            dt=DT, plant=plant, sensor=sensor, q0=setup.q0, progress=False,  # type: ignore[attr-defined]
        )  # fmt: skip
        best = min(best, (time.process_time() - start) / duration)
    return best


def print_engines(duration: float) -> None:
    """Table 2: the closed loop on each plant, the default and a realistic experiment."""
    cases = {
        "default experiment (2-link)": ExperimentConfig(),
        "realistic (UR5)": ExperimentConfig(
            robot="ur5",
            friction="viscous+coulomb",
            armature="identify",
            delay=1,
            noise=(1e-4, 1e-3),
            plant_friction=(0.5, 0.3),
            plant_armature=0.05,
        ),
    }
    header = (
        f"{'closed loop, CPU s per simulated s':<36} {'pinocchio':>10} {'compiled':>10}"
        f" {'ratio':>7}"
    )
    print(f"\n{header}\n{'-' * len(header)}")
    for label, experiment in cases.items():
        conditions = conditions_of(experiment)
        setup = build_setup(experiment, conditions)
        cells = []
        for kind in ("pinocchio", "compiled"):
            plant = conditions_of(experiment.replace(plant=kind)).make_plant(setup.plant, DT)
            sensor = conditions.make_sensor(experiment.seed)
            fp.simulate(setup.model, setup.controller, setup.trajectory, duration=0.05, dt=DT,
                        plant=plant, sensor=sensor, q0=setup.q0, progress=False)  # fmt: skip
            cells.append(_loop_time(setup, plant, sensor, duration))
        print(f"{label:<36} {cells[0]:>10.3f} {cells[1]:>10.3f} {cells[0] / cells[1]:>7.1f}")


def main() -> None:
    """Print table 1, or table 2 with ``--engines``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer calls per timing")
    parser.add_argument("--engines", action="store_true", help="the closed loop on each plant")
    args = parser.parse_args()
    if args.engines:
        print_engines(1.0 if args.quick else 4.0)
        return
    print_updates(300 if args.quick else 2000)


if __name__ == "__main__":
    main()
