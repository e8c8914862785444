"""Coulomb sign: exact ``sign(v)`` or ``tanh(v/eps)``? The identity W theta* = y with friction.

A computed-torque loop (the plant's own inertias, no friction compensation)
tracks a seeded Fourier motion at 1 kHz on a plant with rotor inertia and
viscous + Coulomb friction (``fracpin.plants.PinocchioPlant``, RK4 at a
fifth of the period). The acceleration-free filtered
regressor (alpha = 1, lam = 50) with armature and friction columns is
replayed on the recorded samples, and ``W theta* - y`` is measured after 0.5 s
(theta*: the plant's parameters, friction included). Rows: the smoothing eps of
the plant's Coulomb sign and of the model's (0: the exact sign). Columns: the
relative RMS and max of the residual.

Run: ``.venv/bin/python benchmarks/bench_coulomb_sign.py [--robot ur5] [--duration 5]``
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # small matrices: threads only add noise

import numpy as np

import fracpin as fp
from fracpin.controllers import ComputedTorqueController
from fracpin.regressors.filtered import FilteredRegressor

CASES = ((0.0, 0.0), (0.01, 0.01), (0.05, 0.05), (0.01, 0.0), (0.0, 0.01), (0.01, 0.05))
VISCOUS, COULOMB = 1.0, 0.5


def residual(robot: fp.Robot, plant_eps: float, model_eps: float, duration: float) -> list[float]:
    """Return the relative RMS and max of W theta* - y after 0.5 s."""
    dt = 1e-3
    rng = np.random.default_rng(0)
    series = fp.trajectories.FourierSeries(
        rng.uniform(-0.4, 0.4, (robot.nv, 3)), rng.uniform(-0.4, 0.4, (robot.nv, 3)), 0.5,
        at_rest=True, start=robot.neutral(),
    )  # fmt: skip
    controller = ComputedTorqueController(robot, 20.0, 50.0)
    plant = fp.plants.PinocchioPlant(
        robot, viscous=VISCOUS, coulomb=COULOMB, coulomb_smoothing=plant_eps, timestep=dt / 5
    )
    result = fp.simulate(robot, controller, series, duration=duration, dt=dt, plant=plant,
                         progress=False)  # fmt: skip
    regressor = fp.Regressor(
        robot, friction="viscous+coulomb", armature="identify", coulomb_smoothing=model_eps
    )
    filtered = FilteredRegressor(robot, None, 1.0, 50.0, dt, regressor=regressor)
    theta = filtered.parametrization.from_standard(
        regressor.standard_parameters(viscous=VISCOUS, coulomb=COULOMB)
    )
    errors, torques = [], []
    for k in range(len(result.t)):
        held = result.tau[k - 1] if k else np.zeros(robot.nv)
        W, y = filtered.update(result.q[k], result.v[k], held)
        if result.t[k] > 0.5:
            errors.append(W[0] @ theta - y[0])
            torques.append(y[0])
    e, y = np.array(errors), np.array(torques)
    return [float(np.sqrt(np.mean(e**2) / np.mean(y**2))), float(np.abs(e).max() / np.abs(y).max())]


def main() -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="ur5")
    parser.add_argument("--duration", type=float, default=5.0)
    args = parser.parse_args()
    plain = fp.load_robot(args.robot)
    robot = plain.with_armature(np.random.default_rng(1).uniform(0.01, 0.1, plain.nv))
    print(f"{args.robot}, {args.duration:g} s at 1 kHz, viscous {VISCOUS}, Coulomb {COULOMB}")
    print("| plant eps [rad/s] | model eps [rad/s] | RMS of W theta* - y | max |")
    print("|---|---|---|---|")
    for plant_eps, model_eps in CASES:
        rms, worst = residual(robot, plant_eps, model_eps, args.duration)
        print(f"| {plant_eps:g} | {model_eps:g} | {rms:.1e} | {worst:.1e} |")


if __name__ == "__main__":
    main()
