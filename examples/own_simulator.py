r"""Your own simulator as fracpin's plant: follow the plant protocol, and ``simulate`` drives it.

``TwoLinkSimulator`` knows nothing of fracpin or Pinocchio: it integrates the
paper's 2-link arm from its closed-form equations
(:math:`M(q)\ddot q + C(q,\dot q)\dot q = \tau - F_v \dot q`, the arm in a
horizontal plane) with semi-implicit Euler steps of 0.1 ms, and saturates the
motors. To be a plant it needs ``nq``, ``nv``, the state ``q``, ``v``,
``reset(q, v)`` and ``step(tau, duration) -> applied torque`` (see
``fracpin.types.PlantLike``); ``describe()`` is optional and lands in the
result's metadata. The run below adds a sensor (noise, one sample of delay,
known to the controller) and prints the estimate against the truth.

Run:  python examples/own_simulator.py
"""

import os

import numpy as np

import fracpin as fp
from fracpin.studies import paper


class TwoLinkSimulator:
    """The paper's horizontal 2-link arm, by its closed-form dynamics (a user's own code)."""

    nq = nv = 2

    def __init__(self, theta, viscous=0.2, tau_max=250.0, h=1e-4):
        self.theta = np.asarray(theta, dtype=float)
        self.viscous, self.tau_max, self.h = viscous, tau_max, h
        self._q, self._v = np.zeros(2), np.zeros(2)

    @property
    def q(self):
        """Configuration now [rad] (a copy)."""
        return self._q.copy()

    @property
    def v(self):
        """Joint velocity now [rad/s] (a copy)."""
        return self._v.copy()

    def reset(self, q, v):
        """Start from the state (q, v)."""
        self._q, self._v = np.array(q, dtype=float), np.array(v, dtype=float)

    def acceleration(self, q, v, tau):
        """Joint acceleration [rad/s^2] under the torque tau [N m]."""
        t1, t2, t3, t4 = self.theta
        c2, s2 = np.cos(q[1]), np.sin(q[1])
        M = np.array(
            [[t1 + 2 * t3 * c2 + 2 * t4 * s2, t2 + t3 * c2 + t4 * s2], [t2 + t3 * c2 + t4 * s2, t2]]
        )
        h = t3 * s2 - t4 * c2
        C = np.array([[-h * v[1], -h * (v[0] + v[1])], [h * v[0], 0.0]])
        return np.linalg.solve(M, tau - C @ v - self.viscous * v)

    def step(self, tau, duration):
        """Hold tau for duration [s]; return the torque the motors gave (saturated)."""
        applied = np.clip(tau, -self.tau_max, self.tau_max)
        for _ in range(round(duration / self.h)):
            self._v = self._v + self.h * self.acceleration(self._q, self._v, applied)
            self._q = self._q + self.h * self._v
        return applied

    def describe(self):
        """Settings recorded in the result's metadata."""
        return {"kind": "closed-form 2-link", "viscous": self.viscous, "step": self.h}


def main() -> None:
    duration = float(os.environ.get("FRACPIN_EXAMPLE_DURATION", "5"))
    dt = 1e-3
    robot = fp.load_robot("planar_2link")
    controller = fp.CompositeAdaptiveController(
        robot, Lambda=10.0, KD=30.0, Gamma=paper.GAMMA, lam_f=50.0, alpha=1.0, dt=dt,
        gain="least_squares", parametrization=paper.paper_parametrization(robot),
        theta0=np.zeros(4), delay=1,  # the sensor's delay, known: the filters pair it
    )  # fmt: skip
    trajectory = fp.trajectories.Cosine(paper.TRAJECTORY_AMPLITUDE, paper.TRAJECTORY_FREQUENCY)
    plant = TwoLinkSimulator(paper.THETA_STAR)
    sensor = fp.sensors.Sensor(noise_q=1e-5, noise_v=1e-4, delay=1, seed=0)
    result = fp.simulate(
        robot, controller, trajectory, duration=duration, dt=dt, plant=plant, sensor=sensor,
        progress=False,
    )  # fmt: skip
    print(f"own simulator: {result.metadata['plant_settings']}")
    rms = result.summary(after=min(1.0, 0.5 * duration))["tracking_rms"]
    print(f"{result.nsteps} steps; tracking RMS after 1 s: {np.round(rms, 6)} rad")
    print("theta estimate:", np.round(result.theta[-1], 4), " true:", np.round(paper.THETA_STAR, 4))


if __name__ == "__main__":
    main()
