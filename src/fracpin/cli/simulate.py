"""``fracpin simulate``: the composite adaptive controller on any robot, from a wrong model.

The plant is the robot as loaded (its URDF inertias are the truth). The
controller's model has every body's mass, centre of mass and rotational
inertia scaled by seeded factors in ``[1 - e, 1 + e]`` (``--model-error e``,
physically consistent; see :func:`fracpin.identification.perturbed_robot`),
and it adapts the base parameters. The desired motion is, by default, a
Fourier excitation optimised for the robot's base regressor within its URDF
limits (:func:`fracpin.identification.excitation.optimize_excitation`).

The set-up and scoring of the run (:func:`~fracpin.studies.experiment.prepare`,
:func:`~fracpin.studies.experiment.summarize`) live in
:mod:`fracpin.studies.experiment`; this module parses and prints only.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
import time
import warnings
from typing import Any

import numpy as np

from ..errors import (
    FracpinError,
    FracpinWarning,
    ParameterError,
    UnknownRobotError,
    UnsupportedRobotError,
)
from ..files import write_text
from ..regressors.joint_terms import ARMATURE_MODES, parse_friction
from ..robots.catalog import load_robot
from ..robots.robot import Robot
from ..simulation.simulator import simulate
from ..studies.conditions import Conditions, prepare_under
from ..studies.experiment import Experiment, held_out_scoring, held_out_torques, summarize
from ..validation import closest_names, did_you_mean
from ..viz import figures as plots
from ..viz import run_figures

__all__ = [
    "EXAMPLES",
    "add_parser",
    "conditions_from",
    "resolve_robot",
    "run",
    "write_figures",
]

FIGURE_NAMES = (
    "parameter_error",
    "parameters",
    "tracking",
    "tracking_error",
    "convergence",
    "torques",
    "prediction",
    "excitation",
)
"""The figures of a run (each written as PNG and SVG into ``--out``)."""

EXAMPLES = """examples:
  fracpin simulate --robot ur5 --duration 20 --out runs/ur5
  fracpin simulate --robot panda --alphas 1,0.8,0.5 --gain least_squares --out runs/panda
  fracpin simulate --robot my_arm.urdf --trajectory cosine --duration 5 --dt 5e-4
  fracpin simulate --robot planar_2link --alpha 0.7 --model-error 0.3 --seed 3 --quiet
  fracpin simulate --robot ur5 --plant mujoco --plant-friction 1.0,0.5 --plant-armature 0.05 \
      --noise 1e-4,1e-3 --delay 1 --torque-limits --out runs/ur5_real
  fracpin simulate --robot ur5 --friction viscous+coulomb --armature identify
"""


def resolve_robot(spec: str) -> Robot:
    """A robot from a catalog name or a URDF path.

    Raises:
        UnknownRobotError: Neither a known name nor an existing file.
    """
    path = pathlib.Path(spec).expanduser()
    if path.is_file():
        try:
            return Robot.from_urdf(path)
        except UnsupportedRobotError as exc:
            if exc.details.get("problem") != "mimic joint":
                raise
            joint = exc.details.get("element")
            raise UnsupportedRobotError(  # the keyword arguments are not options of the CLI
                f"{path}: joint {joint!r} is a mimic joint, which fracpin does not support;"
                f" edit a copy of the URDF: make {joint!r} a fixed joint, or delete its"
                " <mimic> element to control it as an independent joint",
                element=joint,
                problem="mimic joint",
            ) from None
    if spec.endswith((".urdf", ".xml")) or "/" in spec:
        raise UnknownRobotError(f"no such URDF file: {spec}", name=spec, available=[])
    try:
        return load_robot(spec)
    except UnknownRobotError as exc:  # in the command line's terms, not the API's
        known = list(exc.available)
        raise UnknownRobotError(
            f"unknown robot {spec!r}{did_you_mean(spec, known)}; 'fracpin robots' lists the"
            f" names ({', '.join(known)}), or give the path of a .urdf file",
            name=spec,
            available=known,
            suggestions=closest_names(spec, known),
        ) from None


def _parameter_error_figure(result: Any, theta_true: np.ndarray) -> Any:
    theta = np.asarray(result.theta, dtype=float)
    err = np.linalg.norm(theta - theta_true, axis=1) / np.linalg.norm(theta_true)
    fig = plots.new_figure(1, height=3.0)
    ax = fig.subplots()
    ax.semilogy(result.t, np.maximum(err, 1e-16))
    ax.set_xlabel("time [s]")
    ax.set_ylabel(r"$\|\hat\theta - \theta^*\| / \|\theta^*\|$")
    ax.grid(True, which="both", alpha=0.3)
    fig.suptitle(run_figures.run_title(result, "Base-parameter error"))
    return fig


def write_figures(
    result: Any, setup: Experiment, out: pathlib.Path, window: float | None = None
) -> list[pathlib.Path]:
    """Write the run's figures (PNG and SVG, :data:`FIGURE_NAMES`) into ``out``.

    Args:
        result: The run.
        setup: Its experiment (plant, truth).
        out: Output folder.
        window: Window of the per-parameter statistics [s] (the trajectory's period).

    Returns:
        The paths written.
    """
    theta_true = setup.theta_true
    theta_final = np.asarray(result.theta[-1], dtype=float)
    held_out = held_out_torques(setup.plant, theta_final, **held_out_scoring(setup))
    figures = {
        "parameter_error": _parameter_error_figure(result, theta_true),
        "parameters": run_figures.plot_parameter_summary(result, theta_true, window=window),
        "tracking": run_figures.plot_joint_motion(result),
        "tracking_error": plots.plot_tracking(
            result, title=run_figures.run_title(result, "Tracking error q ⊖ q_d")
        ),
        "convergence": run_figures.plot_convergence(result),
        "torques": run_figures.plot_torques_against_limits(result, setup.plant.effort_limits),
        "prediction": run_figures.plot_prediction(
            result, held_out.t, held_out.true, held_out.predicted
        ),
    }
    if result.pe.shape[1]:
        figures["excitation"] = plots.plot_excitation(
            result, title=run_figures.run_title(result, "Excitation")
        )
    paths: list[pathlib.Path] = []
    for name, fig in figures.items():
        paths += plots.save_figure(fig, out / name, dpi=110)
    return paths


def _worst_by_unit(values: list[float], units: list[str]) -> str:
    """The largest value of each unit, e.g. ``"3.1e-05 rad, 2.0e-06 m"`` (prismatic joints in m)."""
    worst: dict[str, float] = {}
    for value, unit in zip(values, units, strict=True):
        worst[unit] = max(worst.get(unit, 0.0), float(value))
    return ", ".join(f"{value:.2e} {unit}" for unit, value in worst.items())


def output_names() -> list[str]:
    """Every file name ``fracpin simulate`` may write into ``--out``."""
    figures = [f"{name}.{ext}" for name in FIGURE_NAMES for ext in ("png", "svg")]
    return ["result.npz", "summary.json", *figures]


def previous_outputs(out: pathlib.Path) -> list[pathlib.Path]:
    """The files of an earlier ``fracpin simulate`` run in ``out`` (only names it writes)."""
    return [out / name for name in output_names() if (out / name).is_file()]


def _parse_alphas(args: argparse.Namespace) -> list[float]:
    """The orders of ``--alpha``/``--alphas``, every bad value named at once."""
    if args.alpha is not None and args.alphas is not None:
        raise ParameterError("give --alpha or --alphas, not both", name="alphas", value=args.alphas)
    option = "--alphas" if args.alphas is not None else "--alpha"
    items = (
        [item.strip() for item in args.alphas.split(",") if item.strip()]
        if args.alphas is not None
        else [repr(args.alpha if args.alpha is not None else 1.0)]
    )
    orders: list[float] = []
    bad: list[str] = []
    for item in items:
        try:
            value = float(item)
        except ValueError:
            bad.append(item)
            continue
        if not 0.0 < value <= 1.0:  # also refuses nan
            bad.append(item)
        orders.append(value)
    if bad or not items:
        raise ParameterError(
            f"{option}: every order must be a number in (0, 1], e.g. 1,0.8,0.5;"
            f" bad value(s): {', '.join(bad) if bad else 'none given'}",
            name="alphas",
            value=args.alphas if args.alphas is not None else args.alpha,
            expected="numbers in (0, 1]",
        )
    return orders


def _check_options(args: argparse.Namespace) -> tuple[float, list[float]]:
    """Check the options that need no robot, before loading one; return duration and orders."""
    checks = {"--duration": args.duration, "--dt": args.dt}
    for option, value in checks.items():
        if not (np.isfinite(value) and value > 0.0):
            raise ParameterError(
                f"{option} must be a positive number of seconds, got {value:g}",
                name=option.lstrip("-"),
                value=value,
                expected="> 0 s",
            )
    if args.dt > args.duration:
        raise ParameterError(
            f"--dt {args.dt:g} s is longer than --duration {args.duration:g} s: the run would"
            " have no control step; give a smaller --dt (default 1e-3) or a longer --duration",
            name="dt",
            value=args.dt,
            expected=f"<= {args.duration:g} s",
        )
    if not 0.0 <= args.model_error < 1.0:
        raise ParameterError(
            f"--model-error must lie in [0, 1) (inertias scaled by factors in [1-e, 1+e],"
            f" which must stay positive), got {args.model_error:g}",
            name="model_error",
            value=args.model_error,
            expected="[0, 1)",
        )
    return float(args.duration), _parse_alphas(args)


def _numbers(text: str, name: str, count: int | None = None) -> tuple[float, ...]:
    """Comma-separated numbers of an option (``count`` of them when given)."""
    try:
        values = tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError as exc:
        raise ParameterError(
            f"--{name} must be comma-separated numbers, got {text!r}", name=name, value=text
        ) from exc
    if not values or (count is not None and len(values) != count):
        raise ParameterError(
            f"--{name} needs {count or 'one or more'} comma-separated numbers, got {text!r}",
            name=name, value=text, expected=f"{count} numbers" if count else "numbers",
        )  # fmt: skip
    return values


def conditions_from(args: argparse.Namespace) -> Conditions:
    """The run's plant and sensor conditions from the command-line options."""
    armature = _numbers(args.plant_armature, "plant-armature")
    return Conditions(
        plant=args.plant,
        plant_friction=_numbers(args.plant_friction, "plant-friction", 2),  # type: ignore[arg-type]
        plant_armature=armature[0] if len(armature) == 1 else armature,
        plant_timestep=args.plant_timestep,
        noise=_numbers(args.noise, "noise", 2),  # type: ignore[arg-type]
        delay=args.delay,
        quantization=args.quantization,
        velocity=args.velocity,
        torque_limits=args.torque_limits,
    )


def add_parser(subparsers: Any, parent: argparse.ArgumentParser) -> None:
    """Register ``fracpin simulate``."""
    p = subparsers.add_parser(
        "simulate",
        parents=[parent],
        help="run the composite adaptive controller on any robot from a wrong model",
        description="Simulate the fractional-order composite adaptive controller on a robot"
        " (catalog name or URDF path), starting from a model whose inertias are off by up to"
        " --model-error, tracking an optimised Fourier excitation; write figures, the result"
        " file and a summary.",
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--robot", required=True, help="robot name (see 'fracpin robots') or URDF path")
    p.add_argument("--duration", type=float, default=20.0, help="simulated time [s] (default 20)")
    p.add_argument("--alpha", type=float, help="one fractional order in (0, 1] (default 1)")
    p.add_argument("--alphas", help="a bank of orders, e.g. 1,0.8,0.5 (online selection)")
    p.add_argument(
        "--gain",
        choices=["least_squares", "constant"],
        default="least_squares",
        help="adaptation gain (default least_squares)",
    )
    p.add_argument(
        "--trajectory",
        choices=["fourier", "cosine"],
        default="fourier",
        help="desired motion: optimised Fourier excitation (default) or a raised cosine",
    )
    p.add_argument("--dt", type=float, default=1e-3, help="control period [s] (default 1e-3)")
    p.add_argument("--seed", type=int, default=0, help="seed of the model error and excitation")
    p.add_argument(
        "--model-error",
        type=float,
        default=0.5,
        help="initial model: inertias scaled by factors in [1-e, 1+e] (default 0.5)",
    )
    g = p.add_argument_group(
        "plant and sensor",
        "the simulated arm (its friction and rotor inertia are unknown to the model) and what"
        " the controller measures",
    )
    g.add_argument(
        "--plant", choices=["pinocchio", "mujoco"], default="pinocchio",
        help="simulator: Pinocchio's ABA under RK4 (default) or MuJoCo (extra fracpin[mujoco])",
    )  # fmt: skip
    g.add_argument(
        "--plant-friction", metavar="VISCOUS,COULOMB", default="0,0",
        help="joint friction of the plant [N m s/rad, N m] (MuJoCo: damping, frictionloss)",
    )  # fmt: skip
    g.add_argument(
        "--plant-armature", metavar="A", default="0",
        help="rotor inertia of the plant [kg m^2]: one value, or one a joint (comma-separated)",
    )  # fmt: skip
    g.add_argument(
        "--plant-timestep", type=float, metavar="H",
        help="plant integration step [s] (default: dt divided into steps of at most 2e-4)",
    )  # fmt: skip
    g.add_argument(
        "--torque-limits", action="store_true",
        help="saturate the torque at the URDF effort limits (the controller is told)",
    )  # fmt: skip
    g.add_argument(
        "--noise", metavar="Q,V", default="0,0",
        help="standard deviations of the position [rad] and velocity [rad/s] noise",
    )  # fmt: skip
    g.add_argument(
        "--delay", type=int, default=0, metavar="K",
        help="measurement delay [control samples], known to the controller's filters",
    )  # fmt: skip
    g.add_argument("--quantization", type=float, metavar="RES", help="encoder resolution [rad]")
    g.add_argument(
        "--velocity", choices=["measured", "differentiated"], default="measured",
        help="velocity from a sensor (default) or by differencing the measured positions",
    )  # fmt: skip
    p.add_argument(
        "--friction",
        default="none",
        help="friction parameters the controller identifies: none (default), viscous,"
        " coulomb or viscous+coulomb (+offset: a constant torque per joint)",
    )
    p.add_argument(
        "--armature",
        choices=list(ARMATURE_MODES),
        default="known",
        help="rotor inertia: known to the model (default) or identify (estimated from zero)",
    )
    p.add_argument("--out", default="fracpin_simulate", help="output directory")
    p.add_argument("--no-figures", action="store_true", help="skip the figures")


def run(args: argparse.Namespace) -> int:
    """Run the simulation; returns the exit code."""
    duration, alphas = _check_options(args)
    conditions = conditions_from(args)
    friction = None if args.friction.strip().lower() == "none" else args.friction
    parse_friction(friction)  # a bad --friction fails before the excitation is optimised
    plant = resolve_robot(args.robot)
    conditions.armature(plant)  # one value a joint: checked before the excitation
    out = pathlib.Path(args.out)
    say = (lambda *a: None) if args.quiet else print
    say(f"robot {plant.name}: {plant.nv} joints; preparing the excitation and the controller...")
    start = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", FracpinWarning)
        setup = prepare_under(
            plant,
            conditions,
            alphas=alphas,
            gain=args.gain,
            trajectory=args.trajectory,
            dt=args.dt,
            seed=args.seed,
            model_error=args.model_error,
            friction=friction,
            armature=args.armature,
        )
    for warning in caught:  # missing URDF limits, poor excitation: one line each
        if issubclass(warning.category, FracpinWarning):
            print(f"fracpin simulate: warning: {warning.message}", file=sys.stderr)
        else:
            warnings.showwarning(
                warning.message, warning.category, warning.filename, warning.lineno
            )
    if "condition" in setup.info:
        say(
            f"excitation: condition number {setup.info['initial_condition']:.3g} ->"
            f" {setup.info['condition']:.3g}"
        )
    result = simulate(
        setup.model,
        setup.controller,
        setup.trajectory,
        duration=duration,
        dt=args.dt,
        plant=conditions.make_plant(plant, args.dt),
        q0=setup.q0,
        progress=False if args.quiet else None,
        theta_true=setup.theta_true,
        metadata={"command": "fracpin simulate", **setup.info, "conditions": conditions.describe()},
        sensor=conditions.make_sensor(seed=args.seed),
    )
    summary = summarize(setup, result, settle=min(2.0, 0.5 * duration))
    summary["conditions"] = conditions.describe()
    summary["wall_time"] = time.perf_counter() - start
    try:
        out.mkdir(parents=True, exist_ok=True)
        previous = previous_outputs(out)
        if previous:  # a later run replaces all of an earlier one: no stale figure survives
            say(f"replacing the previous run in {out} ({len(previous)} files)")
            for path in previous:
                path.unlink()
        written = [out / "result.npz"]
        result.save(written[0])
        if not args.no_figures:
            period = float(getattr(setup.trajectory, "period", np.inf))
            window = min(period, 0.5 * duration) if np.isfinite(period) else None
            written += write_figures(result, setup, out, window)
        write_text(out / "summary.json", json.dumps(summary, indent=2))
        written.append(out / "summary.json")
    except OSError as exc:
        raise FracpinError(f"cannot write into {out}: {exc.strerror}", path=str(out)) from exc
    say(
        f"after {summary['duration']:.3g} s: base-parameter error"
        f" {100 * summary['parameter_error_initial']:.3g}% -> "
        f"{100 * summary['parameter_error_final']:.3g}%,"
        f" held-out torque error {100 * summary['held_out_torque_error']:.3g}%,"
        f" tracking RMS after {summary['tracking_rms_after']:.3g} s"
        f" {_worst_by_unit(summary['tracking_rms'], plant.position_units)} (worst joint)"
    )
    say("wrote:")
    for path in written:
        say(f"  {path}")
    if not result.complete:  # Ctrl-C: the partial run is saved, marked incomplete
        print(
            "fracpin simulate: interrupted; saved the partial run (complete=False)", file=sys.stderr
        )
        return 130
    return 0
