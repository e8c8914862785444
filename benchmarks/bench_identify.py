"""Wall time of ``fp.identify`` on a 40 s log at 1 kHz, and how well the result predicts.

For each arm, a 40 s log at 1 kHz (40,001 rows) of a seeded Fourier excitation
is made by inverse dynamics of a "true" arm (every inertia off by up to 30 %
from the URDF, rotor inertia, viscous and Coulomb friction) at the samples,
with 1e-4 rad of white noise on the positions and no velocity column
(``torque="sampled"``: the torque is a measurement at each row). It is then
identified with the defaults (viscous + Coulomb friction, armature identified,
zero-phase smoothing at 20 Hz, filter lam = 30, last 20 % held out).

Printed per arm: the wall and CPU (process) time of ``identify`` (target: under
30 s for the 7-joint Panda; on a loaded machine the CPU time is the fair one,
descheduled time is not counted), the wall time spent in the consistent fit (cvxpy + CLARABEL), the
held-out error of the filtered torque, and the error of the identified model's
torque on another trajectory (5 s, exact states, unfiltered). Wall times on a
shared machine are noisy: compare within one run.

Run: ``.venv/bin/python benchmarks/bench_identify.py [robot ...]``
"""

from __future__ import annotations

import sys
import time

import numpy as np

import fracpin as fp
from fracpin.identification.physical import perturbed_robot
from fracpin.regressors.joint_terms import COULOMB_SMOOTHING, coulomb_sign
from fracpin.trajectories import FourierSeries

DURATION = 40.0
DT = 1e-3


def excitation(robot: fp.Robot, seed: int) -> FourierSeries:
    """Seeded 5-harmonic Fourier motion of 0.1 Hz within half of the joint ranges."""
    rng = np.random.default_rng(seed)
    a = rng.uniform(-1.0, 1.0, (robot.nv, 5))
    b = rng.uniform(-1.0, 1.0, (robot.nv, 5))
    lower = np.maximum(robot.lower_limits, -np.pi)
    upper = np.minimum(robot.upper_limits, np.pi)
    middle = 0.5 * (lower + upper)
    series = FourierSeries(a, b, 0.1, at_rest=True, start=middle)
    span = np.max(np.abs(series(np.linspace(0.0, 10.0, 2001))[0] - middle), axis=0)
    scale = float(np.min(0.25 * (upper - lower) / np.maximum(span, 1e-9)))
    return FourierSeries(scale * a, scale * b, 0.1, at_rest=True, start=middle)


def make_log(
    true: fp.Robot, viscous: np.ndarray, coulomb: np.ndarray, seed: int, duration: float
) -> dict[str, np.ndarray]:
    """Inverse dynamics + friction at the samples; noisy positions; exact v, a kept apart."""
    t = np.arange(round(duration / DT) + 1) * DT
    q, v, a = excitation(true, seed)(t)
    tau = np.array([true.inverse_dynamics(q[k], v[k], a[k]) for k in range(t.size)])
    tau += viscous * v + coulomb * coulomb_sign(v, COULOMB_SMOOTHING)
    noise = 1e-4 * np.random.default_rng(seed + 100).standard_normal(q.shape)
    return {
        "t": t,
        "q": q + noise,
        "tau": tau,
        "joint_names": np.array(true.joint_names),
        "v": v,
        "a": a,
        "q_exact": q,
    }


def run(name: str) -> str:
    """One row of the table."""
    model = fp.load_robot(name)
    rng = np.random.default_rng(0)
    true = perturbed_robot(model, 0.3, seed=0).with_armature(rng.uniform(0.05, 0.3, model.nv))
    viscous, coulomb = rng.uniform(0.2, 1.0, model.nv), rng.uniform(0.2, 1.0, model.nv)
    log = make_log(true, viscous, coulomb, 0, DURATION)
    other = make_log(true, viscous, coulomb, 1, 5.0)
    start, cpu = time.perf_counter(), time.process_time()
    result = fp.identify(
        model, {k: log[k] for k in ("t", "q", "tau", "joint_names")}, torque="sampled"
    )
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    identified = result.identified_robot()
    predicted = np.array(
        [
            identified.inverse_dynamics(other["q_exact"][k], other["v"][k], other["a"][k])
            for k in range(0, other["t"].size, 5)
        ]
    )
    v = other["v"][::5]
    predicted += result.viscous * v + result.coulomb * coulomb_sign(v, COULOMB_SMOOTHING)
    measured = other["tau"][::5]
    error = np.linalg.norm(predicted - measured) / np.linalg.norm(measured)
    return (
        f"| {name} | {model.nv} | {log['t'].size} | {result.base.size} | {wall:.1f} | {cpu:.1f} |"
        f" {result.fit.solver_seconds:.1f} | {result.validation.relative_error:.2%} |"
        f" {error:.2%} |"
    )


def main() -> None:
    """Print the table."""
    names = sys.argv[1:] or ["ur5", "panda"]
    print(
        "| robot | joints | rows | base parameters | identify wall [s] | identify CPU [s] |"
        " consistent fit wall [s] | held-out error (filtered) | other trajectory error |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for name in names:
        print(run(name), flush=True)


if __name__ == "__main__":
    main()
