"""The controller in your own fixed-rate loop: read the state, call update, send the torque.

No ``fracpin.simulate`` here: ``Arm`` stands for your hardware driver (or your
own simulator). It integrates the paper's 2-link arm with RK4 and holds each
torque for one control period, as a motor driver would. The loop is the one
you would run on a robot: every ``dt`` it reads ``(q, v)``, asks the
controller for a torque, clips it to the motor limits (and tells the
controller what was really applied), and sends it.

Set ``FRACPIN_EXAMPLE_REALTIME=1`` to pace the loop with the wall clock.

Run:  python examples/own_control_loop.py
"""

import os
import time

import numpy as np

import fracpin as fp
from fracpin.studies import paper

DT = 1e-3  # 1 kHz control
TAU_MAX = 250.0  # motor limit [N m] (this motion needs about 175)


class Arm:
    """A stand-in for a robot driver: read_state() and send_torque(tau)."""

    def __init__(self, robot: fp.Robot, substeps: int = 4) -> None:
        self.robot, self.substeps = robot, substeps
        self.q, self.v = robot.neutral(), np.zeros(robot.nv)

    def read_state(self) -> tuple[np.ndarray, np.ndarray]:
        """Measured configuration and velocity (copies)."""
        return self.q.copy(), self.v.copy()

    def send_torque(self, tau: np.ndarray) -> None:
        """Apply ``tau`` for one control period (RK4 on the forward dynamics)."""
        h = DT / self.substeps
        for _ in range(self.substeps):
            q, v = self.q, self.v
            a1 = self.robot.forward_dynamics(q, v, tau)
            a2 = self.robot.forward_dynamics(q + h / 2 * v, v + h / 2 * a1, tau)
            a3 = self.robot.forward_dynamics(q + h / 2 * (v + h / 2 * a1), v + h / 2 * a2, tau)
            a4 = self.robot.forward_dynamics(q + h * (v + h / 2 * a2), v + h * a3, tau)
            self.q = q + h * v + h * h / 6 * (a1 + a2 + a3)
            self.v = v + h / 6 * (a1 + 2 * a2 + 2 * a3 + a4)


def main() -> None:
    duration = float(os.environ.get("FRACPIN_EXAMPLE_DURATION", "5"))
    realtime = os.environ.get("FRACPIN_EXAMPLE_REALTIME", "0") == "1"
    robot = fp.load_robot("planar_2link")
    arm = Arm(robot)
    controller = fp.CompositeAdaptiveController(
        robot,
        Lambda=10.0,
        KD=30.0,  # softer than the paper's gains, so that 1 kHz is enough
        Gamma=paper.GAMMA,
        lam_f=50.0,
        alpha=0.7,
        dt=DT,
        gain="least_squares",
        parametrization=paper.paper_parametrization(robot),
        theta0=np.zeros(4),
    )
    trajectory = fp.trajectories.Cosine(paper.TRAJECTORY_AMPLITUDE, paper.TRAJECTORY_FREQUENCY)

    steps, clipped, max_error = round(duration / DT), 0, 0.0
    update_times: list[float] = []
    start = time.perf_counter()
    for k in range(steps):
        t = k * DT
        q, v = arm.read_state()  # 1. read the sensors
        q_d, v_d, a_d = trajectory(t)
        tick = time.perf_counter()
        tau = controller.update(t, q, v, q_d, v_d, a_d)  # 2. one controller step
        update_times.append(time.perf_counter() - tick)
        sent = np.clip(tau, -TAU_MAX, TAU_MAX)
        if not np.array_equal(sent, tau):  # the filters must see the torque really applied
            controller.notify_applied_torque(sent)
            clipped += 1
        arm.send_torque(sent)  # 3. command the motors until the next tick
        max_error = max(max_error, float(np.abs(q - q_d).max()))
        if realtime:
            time.sleep(max(0.0, start + (k + 1) * DT - time.perf_counter()))

    median, worst = np.median(update_times) * 1e6, np.max(update_times) * 1e6
    print(
        f"{steps} steps of {DT * 1e3:g} ms; controller update {median:.0f} µs (worst {worst:.0f})"
    )
    print(f"torque clipped on {clipped} steps; max |q - q_d| = {max_error:.3e} rad")
    print("theta estimate:", np.round(controller.theta, 4), " true:", np.round(paper.THETA_STAR, 4))


if __name__ == "__main__":
    main()
