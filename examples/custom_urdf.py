"""Your own URDF: load it and run the composite adaptive controller on it.

Give a URDF path as the first argument; without one, the example uses the
3-joint arm written below as XML text (``Robot.from_urdf`` takes both). The
controller starts from a wrong model (every inertia 30% too large) and
adapts the robot's base parameters while it tracks a Fourier excitation.

Run:  python examples/custom_urdf.py [my_arm.urdf]
"""

import os
import sys

import numpy as np

import fracpin as fp

ARM = """<robot name="three_link">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0 0 0.15"/><mass value="2.0"/>
    <inertia ixx="0.02" iyy="0.02" izz="0.004" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.15"/>
      <geometry><cylinder radius="0.04" length="0.3"/></geometry></visual></link>
  <link name="l2"><inertial><origin xyz="0.2 0 0"/><mass value="1.5"/>
    <inertia ixx="0.002" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.2 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.035" length="0.4"/></geometry></visual></link>
  <link name="l3"><inertial><origin xyz="0.15 0 0"/><mass value="0.8"/>
    <inertia ixx="0.001" iyy="0.006" izz="0.006" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.15 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.03" length="0.3"/></geometry></visual></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="5"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0 0 0.3"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="100" velocity="5"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0.4 0 0"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="50" velocity="5"/></joint>
</robot>"""

duration = float(os.environ.get("FRACPIN_EXAMPLE_DURATION", "10"))
dt = 1e-3

plant = fp.Robot.from_urdf(sys.argv[1] if len(sys.argv) > 1 else ARM)
model = plant.with_parameters(1.3 * plant.parameters)  # what we believe: 30% too heavy
print(f"{plant.name}: {plant.nv} joints {plant.joint_names}")

base = fp.BaseParameters(plant)
theta_true = base.from_standard(plant.parameters)
rng = np.random.default_rng(0)  # a rich, seeded excitation: 4 harmonics of 0.2 Hz per joint
angles = fp.trajectories.FourierSeries(  # nv joint angles [rad] (or positions [m]), from 0
    a=rng.uniform(-0.5, 0.5, (plant.nv, 4)),
    b=rng.uniform(-0.5, 0.5, (plant.nv, 4)),
    base_frequency=0.2,
    at_rest=True,
    start=np.zeros(plant.nv),
)
# continuous joints store (cos, sin): map the angles to configurations (nq entries)
trajectory = fp.trajectories.ManifoldTrajectory(angles, plant) if plant.nq != plant.nv else angles
q0 = trajectory(0.0)[0]
# K_D scaled to the arm's inertia (a light wrist needs a small K_D at 1 kHz): no closed-loop
# rate M(q)^-1 K_D above 50 1/s along the first 5 s of the motion
KD = fp.damping_gain(model, trajectory, bandwidth=50.0, period=5.0)
controller = fp.CompositeAdaptiveController(
    model,
    Lambda=5.0,
    KD=KD,
    Gamma=1.0,
    lam_f=20.0,
    alphas=[1.0, 0.8, 0.6],  # a bank of orders, the best-excited one is used
    dt=dt,
    gain="least_squares",
)
result = fp.simulate(model, controller, trajectory, duration=duration, dt=dt, plant=plant, q0=q0)

error = np.linalg.norm(result.theta - theta_true, axis=1) / np.linalg.norm(theta_true)
tracking = np.abs(result.e).max(axis=1)  # e = q ⊖ q_d, in angles even on continuous joints
unit = "rad or m" if plant.prismatic.any() else "rad"
print(f"{base.dim} base parameters; relative error of the estimate:")
for t in np.linspace(0.0, result.duration, 5):
    k = round(t / dt)
    print(
        f"  t = {result.t[k]:5.2f} s   {100 * error[k]:6.2f} %   |q ⊖ q_d| = {tracking[k]:.2e}"
        f" {unit}"
    )
