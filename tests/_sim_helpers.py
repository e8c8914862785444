"""Small stand-ins for the simulator's tests: Pinocchio models and a PD controller."""

from __future__ import annotations

import numpy as np
import pinocchio as pin


class PinRobot:
    """The part of the Robot interface that simulate() uses, around a pin.Model."""

    def __init__(self, model: pin.Model, name: str = "standin") -> None:
        self.model = model
        self.data = model.createData()
        self.name = name
        self.nq, self.nv = model.nq, model.nv

    def neutral(self):
        return pin.neutral(self.model)

    def forward_dynamics(self, q, v, tau):
        return pin.aba(self.model, self.data, np.asarray(q), np.asarray(v), np.asarray(tau))

    def integrate(self, q, v):
        return pin.integrate(self.model, np.asarray(q), np.asarray(v))

    def difference(self, q0, q1):
        return pin.difference(self.model, np.asarray(q0), np.asarray(q1))

    def mass_matrix(self, q):
        M = pin.crba(self.model, self.data, np.asarray(q))
        return np.triu(M) + np.triu(M, 1).T


def pendulum(mass=1.0, length=0.5, joint=None, gravity=9.81) -> PinRobot:
    """A point-mass pendulum swinging about y, angle 0 hanging down."""
    model = pin.Model()
    model.gravity.linear = np.array([0.0, 0.0, -gravity])
    joint = pin.JointModelRY() if joint is None else joint
    jid = model.addJoint(0, joint, pin.SE3.Identity(), "hinge")
    inertia = pin.Inertia(mass, np.array([0.0, 0.0, -length]), np.diag([1e-9, 1e-9, 1e-9]))
    model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
    return PinRobot(model, "pendulum")


def planar_2link(m1=1.0, m2=0.8, l1=0.5, lc1=0.25, lc2=0.2) -> PinRobot:
    """A horizontal planar 2-link arm (axes along z, no gravity effect)."""
    model = pin.Model()
    parent = 0
    placement = pin.SE3.Identity()
    for i, (m, lc) in enumerate([(m1, lc1), (m2, lc2)]):
        jid = model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
        inertia = pin.Inertia(m, np.array([lc, 0.0, 0.0]), np.diag([1e-3, 0.1 * m, 0.1 * m]))
        model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
        parent = jid
        placement = pin.SE3(np.eye(3), np.array([l1, 0.0, 0.0]))
    return PinRobot(model, "planar_2link_standin")


class PD:
    """tau = KP (q_d - q) + KD (v_d - v) (+ feed-forward M a_d for a model), with diagnostics."""

    def __init__(self, nv, kp=100.0, kd=20.0, dt=None, raise_at=None):
        self.KP = kp * np.eye(nv)
        self.KD = kd * np.eye(nv)
        self.dt = dt
        self.raise_at = raise_at
        self.theta = np.zeros(2)
        self.diagnostics = {}
        self.calls = 0

    def reset(self):
        self.theta = np.zeros(2)
        self.calls = 0

    def update(self, t, q, v, q_d, v_d, a_d):
        if self.raise_at is not None and t >= self.raise_at:
            raise KeyboardInterrupt
        self.calls += 1
        e = q - q_d
        de = v - v_d
        self.theta = self.theta + np.array([1.0, t])
        s = de + 5.0 * e
        self.diagnostics = {"s": s, "V": 0.5 * float(s @ s), "alpha": 1.0, "pe": [t, 2 * t]}
        return self.KP @ (q_d - q) + self.KD @ (v_d - v)


class Torque:
    """A controller returning a constant torque (default zero)."""

    def __init__(self, tau):
        self.tau = np.asarray(tau, dtype=float)

    def update(self, t, q, v, q_d, v_d, a_d):
        """Return the constant torque."""
        return self.tau


def hold(q, nv):
    """The trajectory that stays at q."""
    q = np.asarray(q, dtype=float)
    return lambda t: (q, np.zeros(nv), np.zeros(nv))


def sine_traj(t):
    return (
        np.array([np.sin(t), 0.5 * np.cos(2 * t)]),
        np.array([np.cos(t), -np.sin(2 * t)]),
        np.array([-np.sin(t), -2 * np.cos(2 * t)]),
    )


def rotor(inertia: float = 0.2) -> PinRobot:
    """A balanced rotor about z: q'' = tau / inertia exactly."""
    return pendulum(mass=inertia / 0.25, length=0.5, gravity=0.0)


def rotor_urdf(inertia: float = 0.05, effort: float = 7.0, name: str = "rotor") -> str:
    """URDF of a balanced rotor about z (centre of mass on the axis): J q'' = tau - friction."""
    return f"""<robot name="{name}">
  <link name="base"/>
  <link name="wheel">
    <inertial>
      <origin xyz="0 0 0.1"/>
      <mass value="1.0"/>
      <inertia ixx="{inertia}" ixy="0" ixz="0" iyy="{inertia}" iyz="0" izz="{inertia}"/>
    </inertial>
  </link>
  <joint name="spin" type="revolute">
    <parent link="base"/>
    <child link="wheel"/>
    <axis xyz="0 0 1"/>
    <limit lower="-100" upper="100" effort="{effort}" velocity="100"/>
  </joint>
</robot>
"""
