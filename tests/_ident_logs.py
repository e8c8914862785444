"""Synthetic joint logs for the identification tests: exact inverse dynamics at the samples."""

from __future__ import annotations

from typing import Any

import numpy as np

import fracpin as fp
from fracpin.regressors.joint_terms import COULOMB_SMOOTHING, coulomb_sign
from fracpin.trajectories import FourierSeries


def excitation(
    robot: fp.Robot, seed: int, *, harmonics: int = 4, f0: float = 0.25
) -> FourierSeries:
    """A seeded Fourier series at rest at t = 0, inside the joint limits (half their range)."""
    rng = np.random.default_rng(seed)
    n = robot.nv
    a = rng.uniform(-1.0, 1.0, (n, harmonics))
    b = rng.uniform(-1.0, 1.0, (n, harmonics))
    lower = np.maximum(robot.lower_limits, -np.pi)
    upper = np.minimum(robot.upper_limits, np.pi)
    middle = 0.5 * (lower + upper)
    series = FourierSeries(a, b, f0, at_rest=True, start=middle)
    t = np.linspace(0.0, 1.0 / f0, 2001)
    span = np.max(np.abs(series(t)[0] - middle), axis=0)
    scale = np.min(0.25 * (upper - lower) / np.maximum(span, 1e-9))
    return FourierSeries(scale * a, scale * b, f0, at_rest=True, start=middle)


def inverse_dynamics_log(
    plant: fp.Robot,
    duration: float,
    dt: float = 1e-3,
    *,
    seed: int = 0,
    viscous: Any = 0.0,
    coulomb: Any = 0.0,
    noise_q: float = 0.0,
    noise_tau: float = 0.0,
) -> dict[str, Any]:
    """Log of ``plant`` on a seeded excitation: torque = inverse dynamics + friction at each sample.

    Returns:
        ``t``, ``q`` (noisy), ``tau`` (noisy, a measurement at each sample: ``torque="sampled"``),
        ``joint_names`` and the exact ``v``, ``a``.
    """
    trajectory = excitation(plant, seed)
    t = np.arange(round(duration / dt) + 1) * dt
    q, v, a = trajectory(t)
    tau = np.array([plant.inverse_dynamics(q[k], v[k], a[k]) for k in range(t.size)])
    tau += np.asarray(viscous) * v + np.asarray(coulomb) * coulomb_sign(v, COULOMB_SMOOTHING)
    rng = np.random.default_rng(seed + 1000)
    return {
        "t": t,
        "q": q + noise_q * rng.standard_normal(q.shape),
        "tau": tau + noise_tau * rng.standard_normal(tau.shape),
        "joint_names": np.array(plant.joint_names),
        "v_exact": v,
        "a_exact": a,
    }


def closed_loop_log(
    model: fp.Robot,
    plant: fp.plants.PinocchioPlant,
    duration: float,
    dt: float = 1e-3,
    *,
    seed: int = 0,
    noise_q: float = 1e-4,
) -> dict[str, Any]:
    """Log of ``plant`` tracking a seeded excitation with a computed-torque controller of ``model``.

    The torque is the command held over each period (``torque="hold"``), the
    positions carry white noise ``noise_q`` [rad], there is no velocity column.
    The exact accelerations at the samples are in ``a_exact``.
    """
    trajectory = excitation(model, seed)
    controller = fp.ComputedTorqueController(model, Lambda=10.0, KD=20.0 * np.ones(model.nv))
    result = fp.simulate(
        model, controller, trajectory, duration=duration, dt=dt, plant=plant, progress=False
    )
    true = plant.robot.with_armature(plant.armature)
    a = np.array(
        [
            true.forward_dynamics(q, v, tau - plant.friction_torque(v))
            for q, v, tau in zip(result.q, result.v, result.tau, strict=True)
        ]
    )
    rng = np.random.default_rng(seed + 2000)
    return {
        "t": result.t,
        "q": result.q + noise_q * rng.standard_normal(result.q.shape),
        "tau": result.tau,
        "joint_names": np.array(model.joint_names),
        "q_exact": result.q,
        "v_exact": result.v,
        "a_exact": a,
    }
