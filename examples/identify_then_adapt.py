"""Identify an arm from a log, write its URDF, and start the adaptive controller from it.

1. A "real" arm (the bundled vertical 2-link arm with every inertia off by up to
   30 % and rotor inertia) is driven by a computed-torque controller along a
   Fourier excitation; its log holds time, joint positions with 1e-4 rad noise
   and the applied torques, no velocity (as from encoders and a motor driver).
2. ``fp.identify`` fits the base parameters and the armature, acceleration-free,
   and the physically consistent estimate closest to the data; the files go to
   ``identified/`` (URDF, parameters.json, report.md).
3. ``fp.controller_start`` turns the estimate and its information into
   ``theta0`` and the initial gain ``P(0)`` of ``CompositeAdaptiveController``
   (least-squares gain), which then tracks another motion on the same arm.

Run:  python examples/identify_then_adapt.py
"""

import os
from pathlib import Path

import numpy as np

import fracpin as fp
from fracpin.identification.physical import perturbed_robot
from fracpin.identification.report import write_identification

duration = float(os.environ.get("FRACPIN_EXAMPLE_DURATION", "20"))
out = Path(os.environ.get("FRACPIN_EXAMPLE_OUT", "identified"))
dt = 1e-3

model = fp.load_robot("planar_2link_vertical")  # what the URDF says
plant = perturbed_robot(model, 0.3, seed=0).with_armature([0.05, 0.02])  # the real arm


def excitation(seed: int) -> fp.trajectories.FourierSeries:
    """A seeded 4-harmonic Fourier motion of 0.25 Hz, at rest at t = 0."""
    rng = np.random.default_rng(seed)
    return fp.trajectories.FourierSeries(
        a=rng.uniform(-0.6, 0.6, (2, 4)),
        b=rng.uniform(-0.6, 0.6, (2, 4)),
        base_frequency=0.25,
        at_rest=True,
        start=[0.0, 0.5],
    )


# 1. the log: positions with encoder noise, torques, no velocity
ct = fp.ComputedTorqueController(model, Lambda=10.0, KD=20.0)
run = fp.simulate(
    model,
    ct,
    excitation(0),
    duration=max(duration, 4.0),
    dt=dt,
    plant=plant,
    substeps=5,
    progress=False,
)
rng = np.random.default_rng(1)
log = {
    "t": run.t,
    "q": run.q + 1e-4 * rng.standard_normal(run.q.shape),
    "tau": run.tau,
    "joint_names": model.joint_names,
}

# 2. identification (write the log as CSV first, as a user would have it)
out.mkdir(parents=True, exist_ok=True)
header = "t," + ",".join(f"q_{j}" for j in model.joint_names) + ","
header += ",".join(f"tau_{j}" for j in model.joint_names)
np.savetxt(
    out / "log.csv",
    np.column_stack([log["t"], log["q"], log["tau"]]),
    delimiter=",",
    header=header,
    comments="",
)
ident = fp.identify(model, out / "log.csv", friction=None, armature="identify")
files = write_identification(ident, out)
start = fp.controller_start(ident)
print(
    f"identified {ident.base.size} base parameters in {ident.fit.seconds:.1f} s;"
    f" held-out filtered torque error {ident.validation.relative_error:.2%}"
)
print(
    f"armature {np.round(ident.armature, 4).tolist()} (true {plant.armature.tolist()};"
    " joint1's regroups with link 1's inertia about its axis)"
)


def mass_matrix_error(robot: fp.Robot) -> float:
    """Largest relative error of M(q) (armature included) against the real arm's, 100 draws."""
    draws = [plant.random_configuration(k) for k in range(100)]
    return max(
        np.linalg.norm(robot.mass_matrix(q) - plant.mass_matrix(q))
        / np.linalg.norm(plant.mass_matrix(q))
        for q in draws
    )


print(
    f"mass matrix error: URDF {mass_matrix_error(model):.2%},"
    f" identified {mass_matrix_error(start.robot):.2%}"
)
print(f"wrote {files.urdf}, {files.parameters}, {files.report}")

# 3. the adaptive controller starts where the identification ended
controller = fp.CompositeAdaptiveController(
    start.robot,
    Lambda=5.0,
    KD=20.0,
    Gamma=start.Gamma,
    theta0=start.theta0,
    lam_f=30.0,
    dt=dt,
    gain="least_squares",
    **start.options,  # the same friction and armature columns as identified
)
result = fp.simulate(
    start.robot,
    controller,
    excitation(7),
    duration=min(duration, 5.0),
    dt=dt,
    plant=plant,
    progress=False,
)
moved = np.linalg.norm(result.theta[-1] - start.theta0) / np.linalg.norm(start.theta0)
last = result.t > result.t[-1] - 1.0
print(
    f"adaptive run: max |q - q_d| over the last second"
    f" {np.abs(result.q - result.q_d)[last].max():.2e}"
    f" rad; the estimate moved {moved:.2%} from theta0"
)
