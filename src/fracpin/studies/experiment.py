"""An adaptation experiment: a robot, a wrong model, an excitation, gains, and its summary.

The plant is the robot as loaded (its URDF inertias are the truth). The
controller's model has every body's mass, centre of mass and rotational
inertia scaled by seeded factors in ``[1 - e, 1 + e]`` (``model_error=e``,
physically consistent; see :func:`fracpin.identification.perturbed_robot`),
and it adapts the base parameters. The desired motion is, by default, a
Fourier excitation optimised for the robot's base regressor within its URDF
limits (:func:`fracpin.identification.excitation.optimize_excitation`).

:func:`prepare` builds the run (:class:`Experiment`), :func:`summarize` scores it
(:func:`held_out_torque_error`). ``fracpin simulate`` and the tests use them,
so that the command and the checks run the same setup.

Example:
    >>> setup = prepare(load_robot("ur5"), alphas=[1.0, 0.8], seed=0)
    >>> result = simulate(setup.model, setup.controller, setup.trajectory, duration=20.0,
    ...                   dt=1e-3, plant=setup.plant, q0=setup.q0)
    >>> summarize(setup, result)["parameter_error_final"]
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..controllers import CompositeAdaptiveController
from ..identification.excitation import optimize_excitation, stacked_regressor
from ..identification.physical import perturbed_robot
from ..regressors.parametrization import BaseParameters
from ..robots.robot import Robot
from ..trajectories import Cosine, FourierSeries, JointLimits, ManifoldTrajectory, sample
from ..validation import check_choice, check_order, positive_scalar
from . import paper

__all__ = [
    "Experiment",
    "damping_gain",
    "held_out_torque_error",
    "held_out_torque_errors",
    "prepare",
    "summarize",
]


@dataclass
class Experiment:
    """Everything a run needs: plant, model, controller, trajectory and the truth.

    Attributes:
        plant: The true robot.
        model: The controller's (wrong) model.
        controller: The composite adaptive controller (base parameters).
        trajectory: Desired motion (configurations for continuous joints).
        theta_true: True base parameters.
        theta0: Initial estimate (the model's base parameters).
        q0: Initial configuration (the desired one at t = 0).
        info: Excitation condition numbers, gains, seeds (JSON-able).
        parametrization: The controller's parametrization (None: the base parameters).
    """

    plant: Robot
    model: Robot
    controller: Any
    trajectory: Any
    theta_true: np.ndarray
    theta0: np.ndarray
    q0: np.ndarray
    info: dict[str, Any] = field(default_factory=dict)
    parametrization: Any = None


def _cosine_trajectory(robot: Robot, frequency: float = 0.5) -> Any:

    lim = JointLimits.from_robot(robot, lower=-np.pi, upper=np.pi, scale=0.9)
    span = lim.upper - lim.lower
    amplitude = np.minimum(0.2 * span, 0.4)
    w = 2 * np.pi * frequency
    amplitude = np.minimum(amplitude, 0.45 * lim.velocity / w)
    # start in the middle of the range, swing up by 2 amplitude (rest at t = 0)
    offset = 0.5 * (lim.lower + lim.upper) - amplitude
    traj = Cosine(amplitude, frequency, offset=offset)
    traj.check_limits(lim)
    return ManifoldTrajectory(traj, robot) if robot.nq != robot.nv else traj


def prepare(
    plant: Robot,
    *,
    alphas: list[float] | None = None,
    gain: str = "least_squares",
    trajectory: str = "fourier",
    dt: float = 1e-3,
    seed: int = 0,
    model_error: float = 0.5,
    harmonics: int = 4,
    base_frequency: float = 0.2,
    maxiter: int = 30,
    bandwidth: float = 150.0,
    Lambda: Any = None,
    lam_f: float | None = None,
    prior: float = 10.0,
    forgetting: float | None = None,
    KD: Any = None,
    Gamma: Any = None,
) -> Experiment:
    r"""Build a run: wrong model, excitation, gains and controller.

    Gains scale with the robot: :math:`K_D` from :func:`damping_gain` (the
    model's mass matrix at the start, scaled so that no closed-loop rate along
    the motion exceeds ``bandwidth`` :math:`\omega` [1/s]); :math:`\Lambda` [1/s]
    is the sliding-surface gain; the least-squares gain starts at
    :math:`P(0) = \mathrm{diag}((\rho\,\theta_0)^2 + 10^{-4})` (``prior`` :math:`\rho`: the
    expected relative error of each initial estimate).

    Args:
        plant: The true robot.
        alphas: Fractional orders (one: fixed order; several: a bank); default ``[1.0]``.
        gain: ``"least_squares"`` or ``"constant"``.
        trajectory: ``"fourier"`` (optimised excitation), ``"cosine"``, or ``"paper"``: the
            paper's case (eq. (29), its parametrization, θ(0) = 0 and, unless given, its
            gains; ``plant`` must be a planar 2-link arm; ``model_error``, ``seed`` and the
            excitation's arguments do not apply).
        dt: Control period [s].
        seed: Seed of the model error and of the excitation's start.
        model_error: Half-width of the scaling factors of the wrong model, in [0, 1).
        harmonics: Harmonics of the Fourier excitation.
        base_frequency: Base frequency of the Fourier excitation [Hz].
        maxiter: SLSQP iterations for the excitation.
        bandwidth: :math:`\omega` of :math:`K_D` [1/s].
        Lambda: :math:`\Lambda` [1/s] (scalar, diagonal or matrix; default 30).
        lam_f: Filter constant :math:`\lambda_f` (default 50).
        prior: :math:`\rho`, relative spread of the initial estimate (sets :math:`P(0)`).
        forgetting: Bounded-gain forgetting rate of the least-squares gain [1/s] (default 2;
            0 for ``"paper"``).
        KD: :math:`K_D` (default from ``bandwidth``, :func:`damping_gain`).
        Gamma: :math:`\Gamma` (default :math:`(\rho\,\theta_0)^2 + 10^{-4}`).

    Returns:
        The setup (the controller is ready; call :func:`fracpin.simulate`).
    """
    orders = [check_order(a) for a in (alphas or [1.0])]
    dt = positive_scalar(dt, "dt")
    check_choice(gain, ("least_squares", "constant"), "gain")
    check_choice(trajectory, ("fourier", "cosine", "paper"), "trajectory")
    if trajectory == "paper":
        return _paper_setup(plant, orders, gain, dt, Lambda, KD, Gamma, lam_f, forgetting)
    forgetting = 2.0 if forgetting is None else forgetting
    model = perturbed_robot(plant, spread=model_error, seed=seed)
    info: dict[str, Any] = {"robot": plant.name, "seed": seed, "model_error": model_error}
    if trajectory == "fourier":
        exc = optimize_excitation(
            plant,
            harmonics=harmonics,
            base_frequency=base_frequency,
            seed=seed,
            maxiter=maxiter,
        )
        traj = exc.trajectory
        info.update(
            trajectory="fourier",
            harmonics=harmonics,
            base_frequency=base_frequency,
            condition=exc.condition,
            initial_condition=exc.initial_condition,
        )
    else:  # "cosine"
        traj = _cosine_trajectory(plant)
        info.update(trajectory="cosine")
    base = BaseParameters(plant)
    theta_true = np.asarray(base.from_standard(plant.parameters), dtype=float)
    theta0 = np.asarray(base.from_standard(model.parameters), dtype=float)
    q0 = np.asarray(traj(0.0)[0], dtype=float)
    if KD is None:
        KD = damping_gain(model, traj, bandwidth, period=float(getattr(traj, "period", 10.0)))
    Gamma = (prior * theta0) ** 2 + 1e-4 if Gamma is None else Gamma
    Lambda = 30.0 if Lambda is None else Lambda
    lam_f = 50.0 if lam_f is None else lam_f
    kwargs: dict[str, Any] = {"alpha": orders[0]} if len(orders) == 1 else {"alphas": orders}
    controller = CompositeAdaptiveController(
        model,
        Lambda=Lambda,
        KD=KD,
        Gamma=Gamma,
        lam_f=lam_f,
        dt=dt,
        gain=gain,
        forgetting=forgetting,
        parametrization=base,
        theta0=theta0,
        theta_true=theta_true,
        **kwargs,
    )
    info.update(
        gain=gain,
        alphas=orders,
        dt=dt,
        Lambda=Lambda,
        bandwidth=bandwidth,
        lam_f=lam_f,
        prior=prior,
        forgetting=forgetting,
        base_parameters=int(base.dim),
    )
    return Experiment(plant, model, controller, traj, theta_true, theta0, q0, info, base)


def _paper_setup(
    plant: Robot,
    orders: list[float],
    gain: str,
    dt: float,
    Lambda: Any,
    KD: Any,
    Gamma: Any,
    lam_f: float | None,
    forgetting: float | None,
) -> Experiment:
    """The paper's case on ``plant``: eq. (29), its parametrization, θ(0) = 0, its gains."""
    parametrization = paper.paper_parametrization(plant)
    theta_true = np.asarray(parametrization.from_standard(plant.parameters), dtype=float)
    gains: dict[str, Any] = {
        "Lambda": paper.LAMBDA if Lambda is None else Lambda,
        "KD": paper.KD if KD is None else KD,
        "Gamma": paper.GAMMA if Gamma is None else Gamma,
        "lam_f": paper.LAM_F if lam_f is None else lam_f,
        "forgetting": 0.0 if forgetting is None else forgetting,
    }
    order: dict[str, Any] = {"alpha": orders[0]} if len(orders) == 1 else {"alphas": orders}
    controller = CompositeAdaptiveController(
        plant, dt=dt, gain=gain, parametrization=parametrization, theta0=paper.THETA0,
        theta_true=theta_true, **gains, **order,
    )  # fmt: skip
    trajectory = Cosine(paper.TRAJECTORY_AMPLITUDE, paper.TRAJECTORY_FREQUENCY)
    info: dict[str, Any] = {
        "robot": plant.name,
        "trajectory": "paper",
        "gain": gain,
        "alphas": orders,
        "dt": dt,
        "lam_f": float(controller.lam_f),
        "forgetting": gains["forgetting"],
        "parameters": list(paper.THETA_NAMES),
    }
    theta0 = np.array(paper.THETA0, dtype=float)
    q0 = np.array(paper.Q0, dtype=float)
    return Experiment(
        plant, plant, controller, trajectory, theta_true, theta0, q0, info, parametrization
    )


def damping_gain(model: Robot, trajectory: Any, bandwidth: float, period: float) -> np.ndarray:
    r"""Damping gain :math:`K_D = \omega\,c\,M(q_0)`: every closed-loop rate at most :math:`\omega`.

    The factor :math:`c = 1/\max_k \lambda_{max}(M(q_k)^{-1} M(q_0))` over samples
    :math:`q_k` of the trajectory keeps :math:`M(q_k)^{-1} K_D \preceq \omega I`
    along the whole motion, so that the sampled loop stays well inside its
    stability region (``bandwidth * dt`` small).

    Args:
        model: The controller's model.
        trajectory: The desired motion.
        bandwidth: :math:`\omega` [1/s].
        period: Time span sampled [s].

    Returns:
        The ``(nv, nv)`` SPD gain.
    """
    import scipy.linalg

    q_samples = sample(trajectory, np.linspace(0.0, period, 50))[0]
    sym = [0.5 * (M + M.T) for M in (np.asarray(model.mass_matrix(q)) for q in q_samples)]
    M0 = sym[0]
    worst = max(float(scipy.linalg.eigh(M0, Mk, eigvals_only=True)[-1]) for Mk in sym)
    return bandwidth / max(worst, 1.0) * M0


def held_out_torque_error(
    plant: Robot,
    theta: np.ndarray,
    *,
    seed: int = 1,
    duration: float = 5.0,
    samples: int = 200,
    parametrization: Any = None,
) -> float:
    r"""Relative RMS torque error of the estimate on another trajectory.

    The held-out motion is a different seeded Fourier series within the
    limits (not optimised); the error is
    :math:`\|Y_b\hat\theta - Y_b\theta^*\|_{RMS} / \|Y_b\theta^*\|_{RMS}`, with the
    columns of ``parametrization`` (default: the base parameters).
    """
    thetas = np.asarray(theta, dtype=float)[None, :]
    errors = held_out_torque_errors(
        plant, thetas, seed=seed, duration=duration, samples=samples,
        parametrization=parametrization,
    )  # fmt: skip
    return float(errors[0])


def held_out_torque_errors(
    plant: Robot,
    thetas: np.ndarray,
    *,
    seed: int = 1,
    duration: float = 5.0,
    samples: int = 200,
    parametrization: Any = None,
) -> np.ndarray:
    """:func:`held_out_torque_error` of every row of ``thetas`` (the regressor built once)."""
    lim = JointLimits.from_robot(plant, lower=-np.pi, upper=np.pi, acceleration=10.0, scale=0.9)
    rng = np.random.default_rng(seed)
    n, harmonics, f0 = int(plant.nv), 3, 0.3
    a = rng.uniform(-1, 1, (n, harmonics))
    b = rng.uniform(-1, 1, (n, harmonics))
    start = 0.5 * (lim.lower + lim.upper)
    series = FourierSeries(a, b, f0, at_rest=True, start=start)
    t = np.linspace(0.0, duration, samples)
    _, v, acc = series(t)
    q_rel = series(t)[0] - start
    half = 0.5 * (lim.upper - lim.lower)
    ratio = max(
        float(np.max(np.abs(q_rel) / half)),
        float(np.max(np.abs(v) / lim.velocity)),
        float(np.max(np.abs(acc) / lim.acceleration)),
    )
    series = FourierSeries(a / ratio * 0.8, b / ratio * 0.8, f0, at_rest=True, start=start)
    traj = ManifoldTrajectory(series, plant) if plant.nq != plant.nv else series
    param = BaseParameters(plant) if parametrization is None else parametrization
    Y = stacked_regressor(plant, traj, t, param)
    tau_true = Y @ param.from_standard(plant.parameters)
    tau_hat = Y @ np.asarray(thetas, dtype=float).T
    mse = np.mean((tau_hat - tau_true[:, None]) ** 2, axis=0)
    return np.asarray(np.sqrt(mse / np.mean(tau_true**2)), dtype=float)


def summarize(setup: Experiment, result: Any, settle: float = 2.0) -> dict[str, Any]:
    """Final parameter error, torque error on a held-out motion, tracking RMS after ``settle``."""
    theta = np.asarray(result.theta[-1], dtype=float)
    err = float(np.linalg.norm(theta - setup.theta_true) / np.linalg.norm(setup.theta_true))
    err0 = float(np.linalg.norm(setup.theta0 - setup.theta_true) / np.linalg.norm(setup.theta_true))
    t = np.asarray(result.t)
    after = t >= settle
    e = np.array(
        [
            setup.plant.difference(qd, q)
            for q, qd in zip(result.q[after], result.q_d[after], strict=True)
        ]
    )
    rms = np.sqrt(np.mean(e**2, axis=0)) if e.size else np.full(setup.plant.nv, np.nan)
    return {
        **setup.info,
        "duration": float(t[-1]),
        "parameter_error_initial": err0,
        "parameter_error_final": err,
        "held_out_torque_error": held_out_torque_error(
            setup.plant, theta, parametrization=setup.parametrization
        ),
        "held_out_torque_error_initial": held_out_torque_error(
            setup.plant, setup.theta0, parametrization=setup.parametrization
        ),
        "tracking_rms_after": settle,
        "tracking_rms": rms.tolist(),
        "tracking_rms_max": float(np.max(rms)),
        "complete": bool(getattr(result, "complete", True)),
    }
