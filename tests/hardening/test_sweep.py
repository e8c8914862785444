"""Exceptions never leak: every public entry point, fed bad arguments, raises a FracpinError.

Each case calls one public function or method with one argument replaced by a
bad value (wrong shape, NaN or infinity, wrong type) and the others valid.
The calls run in one child process, so that a crash of a compiled library
(Pinocchio, BLAS) would be seen as a missing outcome instead of killing the
test session: the case after the last reported one is the culprit. Each test
then checks the outcomes of one (entry point, argument) pair: a
:class:`fracpin.FracpinError` subclass that names the argument, never a
NumPy, SciPy or Pinocchio error, never a silent success.

Run ``python tests/hardening/test_sweep.py`` to print the outcomes.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import subprocess
import sys
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent
NAN, INF = float("nan"), float("inf")

CONTINUOUS_URDF = """<robot name="wheel_arm">
  <link name="base"/>
  <link name="a"><inertial><mass value="1"/>
    <inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="b"><inertial><origin xyz="0.5 0 0"/><mass value="1"/>
    <inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="spin" type="continuous"><parent link="base"/><child link="a"/>
    <axis xyz="0 0 1"/></joint>
  <joint name="elbow" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="1 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="10" velocity="5"/></joint>
</robot>"""


def vectors(n: int, optional: bool = False) -> dict[str, Any]:
    """Bad stand-ins for a float vector of length ``n`` (``None`` too unless ``optional``)."""
    nan = np.zeros(n)
    nan[0] = NAN
    inf = np.zeros(n)
    inf[-1] = -INF
    bad = {
        "short": np.zeros(n - 1),
        "long": np.zeros(n + 1),
        "matrix": np.zeros((n, 1)),
        "scalar": 0.5,
        "nan": nan,
        "inf": inf,
        "text": "ab",
        "texts": ["a"] * n,
        "none": None,
        "complex": np.full(n, 1j),
        "object": object(),
    }
    if optional:
        del bad["none"]
    return bad


def gains(n: int, optional: bool = False) -> dict[str, Any]:
    """Bad stand-ins for an SPD gain of size ``n`` (scalar, vector or matrix)."""
    indefinite = np.eye(n)
    indefinite[0, 0] = -1.0
    skew = np.eye(n)
    skew[0, -1] = 0.5
    bad = {
        "negative": -1.0,
        "zero": 0.0,
        "nan": NAN,
        "inf": INF,
        "indefinite": indefinite,
        "non_symmetric": skew,
        "wrong_size": np.eye(n + 1),
        "text": "high",
        "none": None,
    }
    if optional:
        del bad["none"]
    return bad


def positives(optional: bool = False) -> dict[str, Any]:
    """Bad stand-ins for a finite scalar > 0 (``None`` too unless ``optional``)."""
    bad = {
        "zero": 0.0,
        "negative": -1.0,
        "nan": NAN,
        "inf": INF,
        "text": "fast",
        "none": None,
        "vector": [1.0, 2.0],
    }
    if optional:
        del bad["none"]
    return bad


def orders() -> dict[str, Any]:
    """Bad stand-ins for a fractional order in (0, 1]."""
    return {"zero": 0.0, "above_one": 1.5, "negative": -0.5, "nan": NAN, "text": "half"}


def paths(tmp: Path) -> dict[str, Any]:
    """Bad stand-ins for the path of a result file."""
    garbage = tmp / "garbage.npz"
    garbage.write_bytes(b"\x00\x01not a zip at all" * 10)
    empty = tmp / "empty.npz"
    empty.write_bytes(b"")
    text = tmp / "text.npz"
    text.write_text("hello")
    return {
        "missing": tmp / "missing.npz",
        "directory": tmp,
        "garbage": garbage,
        "empty": empty,
        "text": text,
        "number": 123,
        "none": None,
    }


class Context:
    """Valid objects that the cases call (built on first use, in the child)."""

    def __init__(self, tmp: Path) -> None:
        self.tmp = tmp

    @cached_property
    def fp(self) -> Any:
        """The fracpin package."""
        import fracpin

        return fracpin

    @cached_property
    def robot(self) -> Any:
        """The planar 2-link arm."""
        return self.fp.load_robot("planar_2link")

    @cached_property
    def wheel(self) -> Any:
        """A robot with a continuous joint (nq = 3, nv = 2)."""
        return self.fp.Robot.from_urdf(CONTINUOUS_URDF)

    @cached_property
    def regressor(self) -> Any:
        """The arm's regressor."""
        return self.fp.Regressor(self.robot)

    @cached_property
    def base(self) -> Any:
        """The arm's base parameters."""
        return self.fp.BaseParameters(self.robot)

    def lowpass(self) -> Any:
        """A fresh fractional low-pass for 2 channels."""
        return self.fp.FractionalLowPass(0.5, 120.0, 1e-3, shape=2)

    def bank(self) -> Any:
        """A fresh filter bank for 2 channels."""
        return self.fp.FilterBank([1.0, 0.5], 120.0, 1e-3, shape=2)

    def filtered(self) -> Any:
        """A fresh filtered regressor of the arm."""
        return self.fp.FilteredRegressor(self.robot, None, [1.0, 0.5], 120.0, 1e-3)

    def composite(self, **changes: Any) -> Any:
        """A composite adaptive controller of the arm, ``changes`` applied."""
        kwargs = {
            "Lambda": 20.0,
            "KD": 10.0,
            "Gamma": 1.0,
            "lam_f": 120.0,
            "alpha": 0.7,
            "dt": 1e-3,
            **changes,
        }
        return self.fp.CompositeAdaptiveController(self.robot, **kwargs)

    def slotine_li(self, **changes: Any) -> Any:
        """A Slotine-Li controller of the arm, ``changes`` applied."""
        kwargs = {"Lambda": 20.0, "KD": 10.0, "Gamma": 1.0, "dt": 1e-3, **changes}
        return self.fp.SlotineLiController(self.robot, **kwargs)

    def computed_torque(self, **changes: Any) -> Any:
        """A computed-torque controller of the arm, ``changes`` applied."""
        kwargs = {"Lambda": 20.0, "KD": 10.0, **changes}
        return self.fp.ComputedTorqueController(self.robot, **kwargs)

    def cosine(self) -> Any:
        """A raised-cosine trajectory for the arm."""
        return self.fp.trajectories.Cosine([0.5, 0.5], 1.0)

    def simulate(self, **changes: Any) -> Any:
        """A 10-step simulation of the arm, ``changes`` applied."""
        kwargs = {
            "robot": self.robot,
            "controller": self.computed_torque(),
            "trajectory": self.cosine(),
            "duration": 0.01,
            "dt": 1e-3,
            "progress": False,
            **changes,
        }
        return self.fp.simulate(**kwargs)

    @cached_property
    def result(self) -> Any:
        """A short valid result."""
        return self.simulate()

    @cached_property
    def result_path(self) -> Path:
        """A valid result file."""
        return Path(self.result.save(self.tmp / "good.npz"))


Call = Callable[[Context, Any], Any]
Values = Callable[[Context], dict[str, Any]]


@dataclass(frozen=True)
class Case:
    """One argument of one entry point, and the bad values to try in its place.

    Attributes:
        entry: The entry point, e.g. ``Robot.mass_matrix``.
        arg: The argument replaced.
        call: ``call(ctx, bad)`` makes the call with ``bad`` in place of ``arg``.
        values: ``values(ctx)`` -> label -> bad value.
        names: Names the error may give the argument (default: ``arg``).
    """

    entry: str
    arg: str
    call: Call
    values: Values
    names: tuple[str, ...] = ()

    @property
    def id(self) -> str:
        """Test id: ``<entry>-<arg>``."""
        return f"{self.entry}-{self.arg}"


def _vec(size: Callable[[Context], int]) -> Values:
    return lambda c: vectors(size(c))


NQ = _vec(lambda c: c.robot.nq)
NV = _vec(lambda c: c.robot.nv)
OPTIONAL_NQ: Values = lambda c: vectors(c.robot.nq, optional=True)  # noqa: E731
OPTIONAL_NV: Values = lambda c: vectors(c.robot.nv, optional=True)  # noqa: E731
NP = _vec(lambda c: 10 * c.robot.nbodies)
WHEEL_NQ = _vec(lambda c: c.wheel.nq)


def _gain(c: Context) -> dict[str, Any]:
    return gains(c.robot.nv)


def _positive(c: Context) -> dict[str, Any]:
    return positives()


def _optional_positive(c: Context) -> dict[str, Any]:
    return positives(optional=True)


def _order(c: Context) -> dict[str, Any]:
    return orders()


def _state_cases(entry: str, method: str, args: tuple[str, ...]) -> list[Case]:
    """Cases replacing each state argument of ``robot.<method>(*args)`` in turn."""
    sizes = {"q": NQ, "q0": NQ, "q1": NQ}

    def make(arg: str) -> Case:
        def call(c: Context, bad: Any) -> Any:
            good = {"q": c.robot.neutral(), "q0": c.robot.neutral(), "q1": c.robot.neutral()}
            values = [bad if a == arg else good.get(a, np.zeros(c.robot.nv)) for a in args]
            owner = c.regressor if entry.startswith("Regressor") else c.robot
            return getattr(owner, method)(*values)

        return Case(entry, arg, call, sizes.get(arg, NV))

    return [make(arg) for arg in args]


def _batch_cases(method: str, args: tuple[str, ...]) -> list[Case]:
    """Cases for ``Regressor.<method>_batch``: bad rows, mismatched sample counts."""

    def make(arg: str) -> Case:
        def call(c: Context, bad: Any) -> Any:
            n = 5
            good = {"q": np.zeros((n, c.robot.nq))}
            values = [bad if a == arg else good.get(a, np.zeros((n, c.robot.nv))) for a in args]
            return getattr(c.regressor, f"{method}_batch")(*values)

        def values(c: Context) -> dict[str, Any]:
            size = c.robot.nq if arg == "q" else c.robot.nv
            nan = np.zeros((5, size))
            nan[3, 0] = NAN
            return {
                "fewer_samples": np.zeros((4, size)),
                "wrong_width": np.zeros((5, size + 1)),
                "one_sample_1d": np.zeros(size),
                "nan": nan,
                "text": "ab",
                "none": None,
            }

        return Case(f"Regressor.{method}_batch", arg, call, values, args)

    return [make(arg) for arg in args]


def _kw(entry: str, arg: str, make: Callable[..., Any], values: Values, *names: str) -> Case:
    """A case calling ``make(c, **{arg: bad})``."""
    return Case(entry, arg, lambda c, bad: make(c, **{arg: bad}), values, names)


def _update_cases(entry: str, make: Callable[[Context], Any], time: bool = False) -> list[Case]:
    """Cases for a controller's ``update(t, q, v, q_d, v_d, a_d)`` (and ``t`` if it uses it)."""
    args = ("q", "v", "q_d", "v_d", "a_d")

    def make_case(arg: str) -> Case:
        def call(c: Context, bad: Any) -> Any:
            good = {"q": c.robot.neutral(), "q_d": c.robot.neutral()}
            values = [bad if a == arg else good.get(a, np.zeros(c.robot.nv)) for a in args]
            return make(c).update(0.0, *values)

        return Case(entry, arg, call, NQ if arg in ("q", "q_d") else NV)

    def bad_time(c: Context, bad: Any) -> Any:
        q = c.robot.neutral()
        return make(c).update(bad, q, np.zeros(2), q, np.zeros(2), np.zeros(2))

    times = {"nan": NAN, "inf": INF, "text": "now", "none": None, "vector": [0.0, 1.0]}
    cases = [make_case(a) for a in args]
    return [*cases, Case(entry, "t", bad_time, lambda c: times)] if time else cases


def _no_moving_joint(c: Context) -> dict[str, Any]:
    return {"number": 123, "none": None, "bytes": b"<robot/>", "list": [], "directory": c.tmp}


def _lowpass(c: Context, **kw: Any) -> Any:
    args = {"alpha": 0.5, "lam": 120.0, "dt": 1e-3, **kw}
    return c.fp.FractionalLowPass(**args)


def _bank(c: Context, **kw: Any) -> Any:
    args = {"alphas": [1.0, 0.5], "lam": 120.0, "dt": 1e-3, **kw}
    return c.fp.FilterBank(**args)


def _filtered(c: Context, **kw: Any) -> Any:
    args = {"robot": c.robot, "parametrization": None, "alphas": [1.0], "lam": 120.0, "dt": 1e-3}
    return c.fp.FilteredRegressor(**{**args, **kw})


def _reference(name: str, **kw: Any) -> Callable[..., Any]:
    def call(c: Context, **bad: Any) -> Any:
        args = {"alpha": 0.5, "lam": 120.0, **kw, **bad}
        return getattr(c.fp.fractional, name)(**args)

    return call


def _times(c: Context) -> dict[str, Any]:
    return {"nan": [0.0, NAN], "inf": [INF], "text": "now", "texts": ["a"], "none": None}


def _cosine(c: Context, **kw: Any) -> Any:
    return c.fp.trajectories.Cosine(**{"amplitude": [0.5, 0.5], "frequency": 1.0, **kw})


def _fourier(c: Context, **kw: Any) -> Any:
    args = {"a": np.ones((2, 3)), "b": np.ones((2, 3)), "base_frequency": 0.2, **kw}
    return c.fp.trajectories.FourierSeries(**args)


def _coefficients(c: Context) -> dict[str, Any]:
    nan = np.ones((2, 3))
    nan[1, 2] = NAN
    return {"nan": nan, "inf": np.full((2, 3), INF), "text": "ab", "3d": np.ones((2, 3, 1))}


def _traj_at(c: Context, t: Any) -> Any:
    return c.cosine()(t)


def _load(c: Context, path: Any) -> Any:
    return c.fp.SimulationResult.load(path)


def _save(c: Context, path: Any) -> Any:
    return c.result.save(path)


def _save_paths(c: Context) -> dict[str, Any]:
    blocker = c.tmp / "a_file"
    blocker.write_text("x")
    return {"missing_folder": c.tmp / "no" / "such" / "r.npz", "directory": c.tmp,
            "under_a_file": blocker / "r.npz", "none": None}  # fmt: skip


def _viewer(c: Context) -> Any:
    from fracpin.viz import MeshcatViewer

    return MeshcatViewer(c.robot, server=False)


def _viewer_robot(c: Context, robot: Any) -> Any:
    from fracpin.viz import MeshcatViewer

    return MeshcatViewer(robot, server=False)


def _play(c: Context, result: Any) -> Any:
    return _viewer(c).play(result)


def _play_values(c: Context) -> dict[str, Any]:
    import dataclasses

    other = dataclasses.replace(
        c.result, q=np.zeros((c.result.nsteps, 3)), q_d=np.zeros((c.result.nsteps, 3))
    )
    return {"text": "run.npz", "none": None, "other_robot": other}


def _excitation(c: Context, **kw: Any) -> Any:
    from fracpin.identification.excitation import optimize_excitation

    return optimize_excitation(c.robot, **{"maxiter": 1, "samples": 20, **kw})


def _perturbed(c: Context, **kw: Any) -> Any:
    from fracpin.identification.physical import perturbed_robot

    return perturbed_robot(c.robot, **kw)


def _spreads(c: Context) -> dict[str, Any]:
    return {"one": 1.0, "negative": -0.1, "nan": NAN, "text": "big"}


def _seeds(c: Context) -> dict[str, Any]:
    return {"negative": -1, "float": 1.5, "text": "abc"}


CASES: list[Case] = [
    # ------------------------------------------------------------ robots
    Case("Robot.from_urdf", "path_or_xml", lambda c, bad: c.fp.Robot.from_urdf(bad),
         _no_moving_joint, ("URDF",)),
    _kw("Robot.from_urdf", "locked_joints",
        lambda c, **kw: c.fp.Robot.from_urdf(c.robot.urdf_path, **kw),
        lambda c: {"unknown": ["nope"], "number": 123, "nan": {"joint1": NAN},
                   "all": ["joint1", "joint2"], "text_value": {"joint1": "up"}}),
    _kw("Robot.from_urdf", "armature",
        lambda c, **kw: c.fp.Robot.from_urdf(c.robot.urdf_path, **kw),
        lambda c: {**vectors(2, optional=True), "negative": [-1.0, 0.0]}),
    _kw("Robot.from_urdf", "package_dirs",
        lambda c, **kw: c.fp.Robot.from_urdf(c.robot.urdf_path, **kw),
        lambda c: {"number": 123}),
    _kw("Robot.from_urdf", "mimic",
        lambda c, **kw: c.fp.Robot.from_urdf(c.robot.urdf_path, **kw),
        lambda c: {"unknown": "bogus", "number": 1}),
    Case("load_robot", "name", lambda c, bad: c.fp.load_robot(bad),
         lambda c: {"unknown": "pandaa", "number": 123, "none": None, "empty": "",
                    "traversal": "../../etc/passwd"}, ("robot",)),
    Case("Robot.random_configuration", "rng", lambda c, bad: c.robot.random_configuration(bad),
         lambda c: {"text": "abc", "negative": -1, "float": 1.5}),
    *_state_cases("Robot.integrate", "integrate", ("q", "v")),
    *_state_cases("Robot.difference", "difference", ("q0", "q1")),
    *_state_cases("Robot.within_limits", "within_limits", ("q",)),
    *_state_cases("Robot.mass_matrix", "mass_matrix", ("q",)),
    *_state_cases("Robot.coriolis_matrix", "coriolis_matrix", ("q", "v")),
    *_state_cases("Robot.gravity", "gravity", ("q",)),
    *_state_cases("Robot.inverse_dynamics", "inverse_dynamics", ("q", "v", "a")),
    *_state_cases("Robot.forward_dynamics", "forward_dynamics", ("q", "v", "tau")),
    Case("Robot.mass_matrix", "q_on_manifold",
         lambda c, bad: c.wheel.mass_matrix(bad), WHEEL_NQ, ("q",)),
    Case("Robot.with_parameters", "pi", lambda c, bad: c.robot.with_parameters(bad),
         lambda c: {**vectors(10 * c.robot.nbodies),
                    "negative_mass": -c.robot.parameters,
                    "zero": np.zeros(10 * c.robot.nbodies)}),
    # -------------------------------------------------- regressors, parameters
    Case("Regressor", "robot", lambda c, bad: c.fp.Regressor(bad),
         lambda c: {"text": "planar_2link", "none": None, "model": c.robot.model}),
    *_state_cases("Regressor.torque", "torque", ("q", "v", "a")),
    *_state_cases("Regressor.slotine_li", "slotine_li", ("q", "v", "vr", "ar")),
    *_state_cases("Regressor.momentum", "momentum", ("q", "v")),
    *_state_cases("Regressor.beta", "beta", ("q", "v")),
    *_state_cases("Regressor.gravity", "gravity", ("q",)),
    *_batch_cases("torque", ("q", "v", "a")),
    *_batch_cases("slotine_li", ("q", "v", "vr", "ar")),
    *_batch_cases("momentum", ("q", "v")),
    *_batch_cases("beta", ("q", "v")),
    Case("BaseParameters", "robot", lambda c, bad: c.fp.BaseParameters(bad),
         lambda c: {"text": "planar_2link", "none": None}),
    Case("StandardParameters", "robot", lambda c, bad: c.fp.StandardParameters(bad),
         lambda c: {"text": "planar_2link", "none": None}),
    Case("BaseParameters.project", "Y_std", lambda c, bad: c.base.project(bad),
         lambda c: {"wrong_columns": np.zeros((2, 3)), "text": "ab", "none": None}),
    Case("BaseParameters.from_standard", "pi", lambda c, bad: c.base.from_standard(bad), NP),
    Case("BaseParameters.to_standard", "theta", lambda c, bad: c.base.to_standard(bad),
         lambda c: vectors(c.base.dim)),
    _kw("LinearParametrization", "G",
        lambda c, **kw: c.fp.LinearParametrization(c.robot, **kw),
        lambda c: {"wrong_rows": np.zeros((1, 20)), "wrong_columns": np.zeros((4, 3)),
                   "singular": np.zeros((c.base.dim, 20)), "nan": np.full((4, 20), NAN),
                   "text": "ab"}),
    # --------------------------------------------------------- fractional
    _kw("FractionalLowPass", "alpha", _lowpass, _order),
    _kw("FractionalLowPass", "lam", _lowpass, lambda c: {**positives(), "huge": 1e300}),
    _kw("FractionalLowPass", "dt", _lowpass, _positive),
    _kw("FractionalLowPass", "method", _lowpass, lambda c: {"unknown": "euler", "number": 3}),
    _kw("FractionalLowPass", "hold", _lowpass, lambda c: {"unknown": "cubic", "none": None}),
    _kw("FractionalLowPass", "tol", _lowpass, _optional_positive),
    _kw("FractionalLowPass", "horizon", _lowpass, _optional_positive),
    _kw("FractionalLowPass", "max_modes", _lowpass,
        lambda c: {"zero": 0, "negative": -3, "float": 1.5, "text": "many"}),
    _kw("FractionalLowPass", "shape", _lowpass,
        lambda c: {"negative": (-1,), "text": "ab", "nested": ((2,),)}),
    _kw("FractionalLowPass", "memory", lambda c, **kw: _lowpass(c, method="gl", **kw),
        lambda c: {"zero": 0, "negative": -1, "text": "all"}),
    _kw("FractionalLowPass", "n_pairs", lambda c, **kw: _lowpass(c, method="oustaloup", **kw),
        lambda c: {"zero": 0, "text": "five"}),
    _kw("FractionalLowPass", "band", lambda c, **kw: _lowpass(c, method="oustaloup", **kw),
        lambda c: {"reversed": (10.0, 1.0), "negative": (-1.0, 1.0), "text": "ab",
                   "nan": (NAN, 1.0)}),
    Case("FractionalLowPass.step", "u", lambda c, bad: c.lowpass().step(bad), NV),
    Case("FractionalLowPass.filter", "u_seq", lambda c, bad: c.lowpass().filter(bad),
         lambda c: {"nan": [[0.0, 0.0], [NAN, 0.0]], "wrong_shape": np.zeros((3, 4)),
                    "text": "abc", "texts": [["a", "b"]], "none": None, "scalar": 1.0}),
    _kw("FilterBank", "alphas", _bank,
        lambda c: {**orders(), "empty": [], "nested": [[1.0]], "none": None}),
    _kw("FilterBank", "lam", _bank, _positive),
    _kw("FilterBank", "dt", _bank, _positive),
    Case("FilterBank.step", "u", lambda c, bad: c.bank().step(bad), NV),
    Case("FilterBank.filter", "u_seq", lambda c, bad: c.bank().filter(bad),
         lambda c: {"nan": [[0.0, 0.0], [NAN, 0.0]], "wrong_shape": np.zeros((3, 4)),
                    "text": "abc"}),
    _kw("fractional.step_response", "alpha", _reference("step_response", t=[0.1]), _order),
    _kw("fractional.step_response", "lam", _reference("step_response", t=[0.1]), _positive),
    _kw("fractional.step_response", "t", _reference("step_response"),
        lambda c: {**_times(c), "negative": [-1.0]}),
    _kw("fractional.impulse_response", "t", _reference("impulse_response"), _times),
    _kw("fractional.frequency_response", "w", _reference("frequency_response"), _times),
    # --------------------------------------------------------- control
    _kw("FilteredRegressor", "alphas", _filtered, lambda c: {**orders(), "empty": []}),
    _kw("FilteredRegressor", "lam", _filtered, _positive),
    _kw("FilteredRegressor", "dt", _filtered, _positive),
    _kw("FilteredRegressor", "parametrization", _filtered,
        lambda c: {"unknown": "paper_typo", "number": 3}),
    _kw("FilteredRegressor", "robot", _filtered, lambda c: {"text": "planar_2link"}),
    *[Case("FilteredRegressor.update", arg,
           lambda c, bad, arg=arg: c.filtered().update(
               *[bad if a == arg else (c.robot.neutral() if a == "q" else np.zeros(2))
                 for a in ("q", "v", "tau_applied")]),
           NQ if arg == "q" else NV) for arg in ("q", "v", "tau_applied")],
    _kw("ComputedTorqueController", "Lambda", Context.computed_torque, _gain),
    _kw("ComputedTorqueController", "KD", Context.computed_torque, _gain),
    *_update_cases("ComputedTorqueController.update", Context.computed_torque),
    _kw("SlotineLiController", "Lambda", Context.slotine_li, _gain),
    _kw("SlotineLiController", "KD", Context.slotine_li, _gain),
    _kw("SlotineLiController", "Gamma", Context.slotine_li,
        lambda c: {**gains(c.base.dim), "wrong_size": np.eye(c.base.dim + 1)}),
    _kw("SlotineLiController", "dt", Context.slotine_li, _positive),
    _kw("SlotineLiController", "theta0", Context.slotine_li,
        lambda c: vectors(c.base.dim, optional=True)),
    _kw("SlotineLiController", "parametrization", Context.slotine_li,
        lambda c: {"unknown": "paper_typo", "number": 3}),
    *_update_cases("SlotineLiController.update", Context.slotine_li),
    _kw("CompositeAdaptiveController", "Lambda", Context.composite, _gain),
    _kw("CompositeAdaptiveController", "KD", Context.composite, _gain),
    _kw("CompositeAdaptiveController", "Gamma", Context.composite,
        lambda c: {**gains(c.base.dim), "wrong_size": np.eye(c.base.dim + 1)}),
    _kw("CompositeAdaptiveController", "R", Context.composite,
        lambda c: gains(c.robot.nv, optional=True)),
    _kw("CompositeAdaptiveController", "lam_f", Context.composite, _positive),
    _kw("CompositeAdaptiveController", "alpha", Context.composite, _order),
    _kw("CompositeAdaptiveController", "alphas",
        lambda c, **kw: c.composite(alpha=None, **kw), lambda c: {**orders(), "empty": []}),
    _kw("CompositeAdaptiveController", "dt", Context.composite, _positive),
    _kw("CompositeAdaptiveController", "gain", Context.composite,
        lambda c: {"unknown": "recursive", "number": 1}),
    _kw("CompositeAdaptiveController", "forgetting", Context.composite,
        lambda c: {"negative": -1.0, "nan": NAN, "text": "some"}),
    _kw("CompositeAdaptiveController", "theta0", Context.composite,
        lambda c: vectors(c.base.dim, optional=True)),
    _kw("CompositeAdaptiveController", "theta_true", Context.composite,
        lambda c: vectors(c.base.dim, optional=True)),
    _kw("CompositeAdaptiveController", "dwell_time", Context.composite,
        lambda c: {"negative": -1.0, "nan": NAN, "text": "long"}),
    *_update_cases("CompositeAdaptiveController.update", Context.composite, time=True),
    Case("CompositeAdaptiveController.notify_applied_torque", "tau",
         lambda c, bad: c.composite().notify_applied_torque(bad), NV),
    # ------------------------------------------------------- trajectories
    _kw("Cosine", "amplitude", _cosine, lambda c: {"nan": [NAN, 0.5], "inf": [0.5, INF],
                                                  "text": "ab", "matrix": np.ones((2, 2))}),
    _kw("Cosine", "frequency", _cosine,  # a vector is one frequency per joint
        lambda c: {k: v for k, v in positives().items() if k != "vector"}),
    _kw("Cosine", "offset", _cosine, lambda c: {"nan": [NAN, 0.0], "wrong_size": [0.0] * 3}),
    _kw("FourierSeries", "a", _fourier, _coefficients),
    _kw("FourierSeries", "b", _fourier,
        lambda c: {**_coefficients(c), "mismatch": np.ones((2, 4))}),
    _kw("FourierSeries", "base_frequency", _fourier, _positive),
    Case("Cosine.__call__", "t", _traj_at,
         lambda c: {"nan": NAN, "inf": INF, "text": "now", "none": None}),
    # ---------------------------------------------------------- simulate
    _kw("simulate", "robot", Context.simulate, lambda c: {"text": "planar_2link", "none": None}),
    _kw("simulate", "controller", Context.simulate,
        lambda c: {"none": None, "text": "pd", "no_update": object()}),
    _kw("simulate", "trajectory", Context.simulate,
        lambda c: {"none": None, "number": 3.0,
                   "pair": lambda t: (np.zeros(2), np.zeros(2))}),
    _kw("simulate", "duration", Context.simulate, _positive),
    _kw("simulate", "dt", Context.simulate, _positive),
    _kw("simulate", "q0", Context.simulate, OPTIONAL_NQ),
    _kw("simulate", "v0", Context.simulate, OPTIONAL_NV),
    _kw("simulate", "substeps", Context.simulate,
        lambda c: {"zero": 0, "float": 1.5, "text": "four", "none": None}),
    _kw("simulate", "torque_limits", Context.simulate,
        lambda c: {**{k: v for k, v in vectors(2, optional=True).items() if k != "scalar"},
                   "negative": [-1.0, 1.0], "nan_limit": NAN}),
    _kw("simulate", "plant", Context.simulate,
        lambda c: {"other_size": c.wheel, "text": "planar_2link"}),
    _kw("simulate", "max_speed", Context.simulate, _positive),
    Case("SimulationResult.load", "path", _load, lambda c: paths(c.tmp), ("",)),
    Case("SimulationResult.save", "path", _save, _save_paths, ("",)),
    # ------------------------------------------- viewer, excitation, identification
    Case("MeshcatViewer", "robot", _viewer_robot,
         lambda c: {"text": "planar_2link", "none": None}),
    Case("MeshcatViewer.display", "q", lambda c, bad: _viewer(c).display(bad), NQ),
    Case("MeshcatViewer.play", "result", _play, _play_values),
    _kw("MeshcatViewer.play", "speed", lambda c, **kw: _viewer(c).play(c.result, **kw),
        _positive),
    Case("MeshcatViewer.to_html", "path", lambda c, bad: _viewer(c).to_html(bad),
         lambda c: {k: v for k, v in _save_paths(c).items() if k != "missing_folder"}, ("",)),
    _kw("optimize_excitation", "harmonics", _excitation,
        lambda c: {"zero": 0, "negative": -2, "float": 2.5, "text": "five"}),
    _kw("optimize_excitation", "base_frequency", _excitation, _positive),
    _kw("optimize_excitation", "seed", _excitation, _seeds),
    _kw("perturbed_robot", "spread", _perturbed, _spreads),
    _kw("perturbed_robot", "seed", _perturbed, _seeds),
]  # fmt: skip


# ------------------------------------------------------------------ the CLI
@dataclass(frozen=True)
class CliCase:
    """One bad command line: ``fracpin <argv>`` must exit 2 with a one-line error."""

    id: str
    argv: tuple[str, ...]
    needle: str


def _cli_cases() -> list[CliCase]:
    s = ("simulate", "--robot", "planar_2link", "--trajectory", "cosine", "--no-figures",
         "--duration", "0.01", "--quiet")  # fmt: skip
    r = ("reproduce", "--quiet", "--no-runs")
    v = ("view", "--robot", "planar_2link", "--no-browser", "--quiet")
    return [
        CliCase("unknown-command", ("fly",), "invalid choice"),
        CliCase("simulate-unknown-robot", ("simulate", "--robot", "pandaa"), "pandaa"),
        CliCase("simulate-missing-urdf", ("simulate", "--robot", "no/such.urdf"), "no/such"),
        CliCase("simulate-not-a-number", (*s, "--dt", "fast"), "--dt"),
        CliCase("simulate-nan-duration", (*s, "--duration", "nan"), "duration"),
        CliCase("simulate-negative-dt", (*s, "--dt", "-1e-3"), "dt"),
        CliCase("simulate-alpha-above-one", (*s, "--alpha", "2"), "alpha"),
        CliCase("simulate-bad-alphas", (*s, "--alphas", "1,x"), "alphas"),
        CliCase("simulate-alpha-and-alphas", (*s, "--alpha", "1", "--alphas", "1,0.5"), "alpha"),
        CliCase("simulate-model-error-one", (*s, "--model-error", "1.5"), "model_error"),
        CliCase("simulate-out-under-a-file", (*s, "--out", "{blocker}/out"), "{blocker}"),
        CliCase("reproduce-negative-duration", (*r, "--out", "{tmp}/r", "--duration", "-1"),
                "duration"),
        CliCase("reproduce-nan-dt", (*r, "--out", "{tmp}/r", "--dt", "nan"), "dt"),
        CliCase("reproduce-zero-processes", (*r, "--out", "{tmp}/r", "--processes", "0"),
                "processes"),
        CliCase("reproduce-out-is-a-file", (*r, "--out", "{blocker}"), "--out"),
        CliCase("view-unknown-robot", ("view", "--robot", "pandaa", "--no-browser"), "pandaa"),
        CliCase("view-missing-result", (*v, "--result", "{tmp}/missing.npz"), "missing.npz"),
        CliCase("view-garbage-result", (*v, "--result", "{garbage}"), "garbage"),
        CliCase("view-negative-speed", (*v, "--result", "{good}", "--speed", "-1"), "speed"),
        CliCase("view-html-under-a-file", (*v, "--html", "{blocker}/x.html"), "{blocker}"),
        CliCase("robots-json-under-a-file", ("robots", "--quiet", "--json", "{blocker}/r.json"),
                "{blocker}"),
    ]  # fmt: skip


CLI_CASES = _cli_cases()


# ------------------------------------------------------------ child process
def _describe(exc: BaseException) -> dict[str, Any]:
    from fracpin.errors import FracpinError

    record: dict[str, Any] = {
        "type": f"{type(exc).__module__}.{type(exc).__qualname__}",
        "message": str(exc)[:300],
        "fracpin": isinstance(exc, FracpinError),
    }
    if isinstance(exc, FracpinError):
        record["name"] = str(exc.details.get("name", ""))
    return record


def _run_case(ctx: Context, case: Case) -> dict[str, Any]:
    try:
        values = case.values(ctx)
    except Exception as exc:  # the test's own set-up failed: report it as such
        return {"setup": _describe(exc)}
    out: dict[str, Any] = {}
    for label, bad in values.items():
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                value = case.call(ctx, bad)
            out[label] = {"returned": type(value).__name__}
        except Exception as exc:
            out[label] = _describe(exc)
    return {"values": out}


def _run_cli(ctx: Context, case: CliCase) -> dict[str, Any]:
    from fracpin.cli import main

    blocker = ctx.tmp / "blocker"
    blocker.write_text("a file where a folder is expected")
    fields = {"tmp": ctx.tmp, "blocker": blocker, "garbage": ctx.tmp / "garbage.npz",
              "good": ctx.result_path}  # fmt: skip
    (ctx.tmp / "garbage.npz").write_bytes(b"PK\x03\x04 truncated")
    argv = [a.format(**fields) for a in case.argv]
    err, out = io.StringIO(), io.StringIO()
    try:
        with (
            contextlib.redirect_stderr(err),
            contextlib.redirect_stdout(out),
            warnings.catch_warnings(),
        ):
            warnings.simplefilter("ignore")
            code: Any = main(argv)
    except BaseException as exc:
        return {"escaped": _describe(exc), "stderr": err.getvalue()}
    return {"code": code, "stderr": err.getvalue(), "needle": case.needle.format(**fields)}


def child(tmp: Path, only: str | None = None) -> None:
    """Run every case, printing one JSON line per case as soon as it is done."""
    ctx = Context(tmp)
    for case in CASES:
        if only is None or case.id == only:
            print(json.dumps({"id": case.id, **_run_case(ctx, case)}), flush=True)
    for cli in CLI_CASES:
        if only is None or f"cli-{cli.id}" == only:
            print(json.dumps({"id": f"cli-{cli.id}", **_run_cli(ctx, cli)}), flush=True)


# ------------------------------------------------------------------- tests
@pytest.fixture(scope="module")
def outcomes(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    """Run the whole sweep once in a child process; id -> outcome."""
    tmp = tmp_path_factory.mktemp("sweep")
    env = {**os.environ, "FRACPIN_NO_BROWSER": "1", "MPLBACKEND": "Agg"}
    proc = subprocess.run(
        [sys.executable, __file__, "--child", str(tmp)],
        capture_output=True, text=True, timeout=600, env=env, check=False,
    )  # fmt: skip
    records: dict[str, Any] = {}
    for line in proc.stdout.splitlines():
        if line.startswith("{"):
            record = json.loads(line)
            records[record.pop("id")] = record
    records["__process__"] = {"returncode": proc.returncode, "stderr": proc.stderr[-2000:]}
    return records


def _missing(outcomes: dict[str, Any], case_id: str) -> str:
    proc = outcomes["__process__"]
    return (
        f"no outcome for {case_id}: the child process died (exit {proc['returncode']})"
        f" at or before this case\n{proc['stderr']}"
    )


def test_sweep_process_did_not_crash(outcomes: dict[str, Any]) -> None:
    """The child that ran every bad call exited normally (no segfault, no abort)."""
    proc = outcomes["__process__"]
    assert proc["returncode"] == 0, proc["stderr"]
    assert len(outcomes) - 1 == len(CASES) + len(CLI_CASES)


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_bad_argument_raises_fracpin_error(outcomes: dict[str, Any], case: Case) -> None:
    """Every bad value of this argument raises a FracpinError naming it; nothing else escapes."""
    record = outcomes.get(case.id)
    assert record is not None, _missing(outcomes, case.id)
    assert "setup" not in record, f"the case's own set-up failed: {record['setup']}"
    names = case.names or (case.arg,)
    problems = []
    for label, result in record["values"].items():
        if "returned" in result:
            problems.append(f"{label}: accepted silently (returned {result['returned']})")
        elif not result["fracpin"]:
            problems.append(f"{label}: leaked {result['type']}: {result['message']}")
        elif not any(n == result["name"] or n in result["message"] for n in names):
            problems.append(f"{label}: {result['type']} does not name {names}: {result['message']}")
    assert not problems, f"{case.id}:\n  " + "\n  ".join(problems)


@pytest.mark.parametrize("case", CLI_CASES, ids=[c.id for c in CLI_CASES])
def test_bad_command_line_exits_2_with_one_line(outcomes: dict[str, Any], case: CliCase) -> None:
    """A bad command line exits with code 2 and a short error naming the culprit, no traceback."""
    record = outcomes.get(f"cli-{case.id}")
    assert record is not None, _missing(outcomes, f"cli-{case.id}")
    assert "escaped" not in record, f"main() raised {record['escaped']}"
    stderr = record["stderr"]
    assert record["code"] == 2, f"exit code {record['code']}, stderr: {stderr}"
    assert "Traceback" not in stderr, stderr
    assert record["needle"] in stderr, stderr
    lines = [line for line in stderr.splitlines() if line.strip()]
    error_lines = [line for line in lines if "error:" in line]
    assert len(error_lines) == 1, stderr


def test_no_command_prints_help_and_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    """``fracpin`` alone prints the help listing the commands and exits with code 2."""
    from fracpin.cli import main

    assert main([]) == 2
    out = capsys.readouterr().out
    assert "COMMAND" in out
    assert all(name in out for name in ("reproduce", "simulate", "view", "robots"))


if __name__ == "__main__":
    if len(sys.argv) >= 3 and sys.argv[1] == "--child":
        sys.path.insert(0, str(HERE))
        child(Path(sys.argv[2]), sys.argv[3] if len(sys.argv) > 3 else None)
    else:  # print a readable report of every outcome
        import tempfile

        with tempfile.TemporaryDirectory() as folder:
            child(Path(folder))
