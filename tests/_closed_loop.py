"""A minimal sampled closed loop for the controller tests, independent of fracpin.simulate.

The controller is sampled every ``dt`` and its torque held (zero-order hold)
while the plant, Pinocchio's forward dynamics, is integrated with RK4 substeps.
The tests that check the controller against independent computations use this
loop, so that a fault in the simulator cannot hide a fault in a controller
(or the reverse); the convergence and Lyapunov tests use ``fracpin.simulate``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin


@dataclass
class Run:
    """What one closed-loop run recorded, one row per control sample."""

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    e: np.ndarray
    tau: np.ndarray
    theta: np.ndarray
    diagnostics: dict[str, np.ndarray] = field(default_factory=dict)


def run_closed_loop(
    plant: Any,
    controller: Any,
    trajectory: Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]],
    duration: float,
    dt: float,
    *,
    q0: np.ndarray | None = None,
    v0: np.ndarray | None = None,
    substeps: int = 2,
    keys: tuple[str, ...] = (),
    friction: Callable[[np.ndarray], np.ndarray] | None = None,
) -> Run:
    """Run ``controller`` on ``plant`` along ``trajectory`` and record every sample.

    ``friction(v)`` [N m], if given, opposes the applied torque in the plant's
    dynamics; the plant's rotor inertia is ``plant.model.armature`` (in Pinocchio's ABA).
    """
    nsteps = round(duration / dt)
    q = np.zeros(plant.nq) if q0 is None else np.array(q0, dtype=float)
    v = np.zeros(plant.nv) if v0 is None else np.array(v0, dtype=float)
    h = dt / substeps
    rows: dict[str, list[Any]] = {k: [] for k in ("t", "q", "v", "e", "tau", "theta", *keys)}

    model = plant.model  # Pinocchio directly: the plant's own (true) parameters
    data = model.createData()

    def f(q_: np.ndarray, v_: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        applied = tau if friction is None else tau - friction(v_)
        return v_, pin.aba(model, data, q_, v_, applied).copy()

    def step(q_: np.ndarray, dq: np.ndarray) -> np.ndarray:
        return pin.integrate(model, q_, dq)

    controller.reset()
    for k in range(nsteps + 1):
        t = k * dt
        q_d, v_d, a_d = trajectory(t)
        tau = np.asarray(controller.update(t, q, v, q_d, v_d, a_d), dtype=float)
        diag = controller.diagnostics
        for name, value in (("t", t), ("q", q), ("v", v), ("e", diag["e"]), ("tau", tau)):
            rows[name].append(np.copy(value))
        rows["theta"].append(controller.theta)
        for key in keys:
            rows[key].append(np.copy(diag[key]))
        for _ in range(substeps):
            # RK4 on (q, v), configurations moved with robot.integrate (exact for
            # revolute, prismatic and continuous joints: their groups commute)
            k1q, k1v = f(q, v, tau)
            k2q, k2v = f(step(q, h / 2 * k1q), v + h / 2 * k1v, tau)
            k3q, k3v = f(step(q, h / 2 * k2q), v + h / 2 * k2v, tau)
            k4q, k4v = f(step(q, h * k3q), v + h * k3v, tau)
            q = step(q, h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q))
            v = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    arrays = {name: np.array(values) for name, values in rows.items()}
    return Run(
        t=arrays["t"],
        q=arrays["q"],
        v=arrays["v"],
        e=arrays["e"],
        tau=arrays["tau"],
        theta=arrays["theta"],
        diagnostics={key: arrays[key] for key in keys},
    )


def paper_trajectory() -> Any:
    """The desired motion of the paper's case study, eq. (29), from the paper's constants."""
    from fracpin import trajectories
    from fracpin.studies import paper

    return trajectories.Cosine(paper.TRAJECTORY_AMPLITUDE, paper.TRAJECTORY_FREQUENCY)
