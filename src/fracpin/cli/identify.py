"""``fracpin identify``: identify an arm from a log; write a URDF, parameters and a report."""

from __future__ import annotations

import argparse
import pathlib
from typing import Any

from ..identification.offline import TORQUE_TIMINGS, identify
from ..identification.report import write_identification
from ..regressors.joint_terms import ARMATURE_MODES, COULOMB_SMOOTHING
from ..viz.figures import save_figure
from ..viz.identification import plot_validation
from .commands import SUMMARIES
from .simulate import resolve_robot

EXAMPLES = """examples:
  fracpin identify arm.csv --robot my_arm.urdf --out ident/
  fracpin identify run.npz --robot panda --out ident/ --friction viscous --armature known
  fracpin identify arm.csv --robot ur5 --out ident/ --lam 20 --velocity-cutoff 15 --holdout 0.25

The log is a CSV with a header (t, q_<joint>..., optional v_<joint>..., tau_<joint>...)
or an .npz with t, q, optional v, tau, joint_names. Writes DIR/identified.urdf,
DIR/parameters.json, DIR/report.md and DIR/validation.png.
"""


def add_parser(subparsers: Any, parent: argparse.ArgumentParser) -> None:
    """Register ``fracpin identify``."""
    parser = subparsers.add_parser(
        "identify",
        parents=[parent],
        help=SUMMARIES["identify"],
        description=__doc__,
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("log", help="joint log (.csv or .npz)")
    parser.add_argument(
        "--robot", required=True, metavar="ROBOT", help="URDF path or robot name (fracpin robots)"
    )
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder")
    parser.add_argument(
        "--friction",
        default="viscous+coulomb",
        metavar="KINDS",
        help="friction columns: none, viscous, coulomb, viscous+coulomb (+offset)",
    )
    parser.add_argument("--armature", default="identify", choices=list(ARMATURE_MODES))
    parser.add_argument(
        "--lam", type=float, default=30.0, metavar="X", help="filter constant [1/s^alpha]"
    )
    parser.add_argument(
        "--alpha", type=float, default=1.0, metavar="ALPHA", help="filter order in (0, 1]"
    )
    parser.add_argument(
        "--velocity-cutoff",
        type=float,
        default=20.0,
        metavar="HZ",
        help="zero-phase smoothing cut-off [Hz]",
    )
    parser.add_argument(
        "--holdout",
        type=float,
        default=0.2,
        metavar="FRACTION",
        help="fraction of the log kept for validation",
    )
    parser.add_argument("--torque", default="hold", choices=list(TORQUE_TIMINGS))
    parser.add_argument(
        "--coulomb-smoothing",
        type=float,
        default=COULOMB_SMOOTHING,
        metavar="EPS",
        help="eps [rad/s] of the Coulomb sign tanh(v/eps); 0: exact sign",
    )


def run(args: argparse.Namespace) -> int:
    """Identify, write the files, print a summary."""
    robot = resolve_robot(args.robot)
    result = identify(
        robot,
        args.log,
        friction=args.friction,
        armature=args.armature,
        lam=args.lam,
        alpha=args.alpha,
        velocity_cutoff=args.velocity_cutoff,
        holdout=args.holdout,
        torque=args.torque,
        coulomb_smoothing=args.coulomb_smoothing,
    )
    out = pathlib.Path(args.out)
    figure = None
    if result.validation is not None:
        save_figure(plot_validation(result), out / "validation")
        figure = "validation.png"
    files = write_identification(result, out, figure=figure)
    if not args.quiet:
        fit = result.fit
        print(
            f"identified {result.base.size} base parameters of {robot.name} in {fit.seconds:.1f} s"
        )
        print(
            f"  residual {fit.relative_ls:.3%} (least squares), {fit.relative_consistent:.3%}"
            f" (consistent); condition number {fit.condition:.3g}"
        )
        if result.validation is not None:
            print(f"  held-out filtered torque error {result.validation.relative_error:.3%}")
        if result.non_physical_ls:
            print(f"  least squares was not physical for: {', '.join(result.non_physical_ls)}")
        for item in result.unexcited:
            print(f"  not excited: {item}")
        print(f"  wrote {files.urdf}, {files.parameters}, {files.report}")
    return 0
