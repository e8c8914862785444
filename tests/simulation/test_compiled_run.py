"""Compiled stretches of a run: the ordinary loop's results, errors and controller state."""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
import pytest

import fracpin as fp
from fracpin.errors import SimulationDiverged
from fracpin.simulation import compiled_run, simulator

DT = 2e-4
FIELDS = ("q", "v", "tau", "theta", "e_i", "s", "alpha", "pe", "V")


def _paper(gain: str = "least_squares", alphas: tuple[float, ...] = (1.0, 0.7, 0.5)) -> Any:
    robot, paper = fp.load_robot("planar_2link"), fp.paper
    return fp.CompositeAdaptiveController(
        robot, paper.LAMBDA, paper.KD, paper.GAMMA, paper.LAM_F, alphas=list(alphas), dt=DT,
        gain=gain, parametrization=paper.paper_parametrization(robot), theta0=paper.THETA0,
        theta_true=paper.THETA_STAR,
    )  # fmt: skip


def _simulate(controller: Any, compiled: bool, duration: float, monkeypatch: Any,
              **options: Any) -> fp.SimulationResult:  # fmt: skip
    """``fp.simulate`` on the compiled plant, with or without the compiled stretches."""
    build = compiled_run.CompiledRun.build
    monkeypatch.setattr(simulator.CompiledRun, "build", build if compiled else lambda *a: None)
    robot = controller.robot
    plant = options.pop("plant", None) or fp.plants.PinocchioPlant(robot, engine="compiled")
    traj = options.pop("trajectory", None) or fp.paper.trajectory()
    q0 = options.pop("q0", fp.paper.Q0)
    return fp.simulate(robot, controller, traj, duration, DT, plant=plant, q0=q0,
                       progress=options.pop("progress", False), **options)  # fmt: skip


def _assert_close(a: fp.SimulationResult, b: fp.SimulationResult, rtol: float = 1e-10) -> None:
    assert a.nsteps == b.nsteps
    for name in (*FIELDS, "e"):
        x, y = getattr(a, name), getattr(b, name)
        scale = max(float(np.max(np.abs(y))), 1e-300)
        # pe, a smallest eigenvalue, carries the rounding of the largest one's scale
        floor = 1e-12 if name == "pe" else 0.0
        assert float(np.max(np.abs(x - y))) <= rtol * scale + floor, name
    for key, value in b.extras.items():
        scale = max(float(np.max(np.abs(value))), 1e-300)
        assert float(np.max(np.abs(a.extras[key] - value))) <= rtol * scale, key


@pytest.mark.parametrize("gain", ["least_squares", "constant"])
@pytest.mark.parametrize("alphas", [(1.0, 0.7, 0.5), (0.7,)])
def test_a_compiled_run_is_the_ordinary_loop_to_rounding(
    gain: str, alphas: tuple[float, ...], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Paper case, 0.4 s: every row (state, torque, estimate, diagnostics) within 1e-10 relative."""
    fast = _simulate(_paper(gain, alphas), True, 0.4, monkeypatch)
    plain = _simulate(_paper(gain, alphas), False, 0.4, monkeypatch)
    _assert_close(fast, plain)


def test_most_steps_run_in_the_compiled_kernel(monkeypatch: pytest.MonkeyPatch) -> None:
    """The ordinary loop runs only the selector's refresh steps (1 in 100) and the first two."""
    done = {"steps": 0}
    original = compiled_run.CompiledRun.run

    def counted(self: Any, k: int, *args: Any) -> tuple[int, int]:
        end, stop = original(self, k, *args)
        done["steps"] += end - k
        return end, stop

    monkeypatch.setattr(compiled_run.CompiledRun, "run", counted)
    _simulate(_paper(), True, 0.2, monkeypatch)
    steps = round(0.2 / DT)
    assert done["steps"] >= 0.97 * steps


def test_the_controller_after_a_compiled_run_is_as_after_the_ordinary_loop(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Estimate, gain, filters and diagnostics left as the ordinary loop leaves them."""
    fast, plain = _paper(), _paper()
    _simulate(fast, True, 0.3, monkeypatch)
    _simulate(plain, False, 0.3, monkeypatch)
    np.testing.assert_allclose(fast.theta, plain.theta, rtol=1e-10, atol=0)
    np.testing.assert_allclose(fast.adaptation.P_inv, plain.adaptation.P_inv, rtol=1e-10)
    np.testing.assert_allclose(fast.filtered._output, plain.filtered._output, rtol=1e-9, atol=1e-12)
    assert fast.selector._count == plain.selector._count
    assert set(fast.diagnostics) == set(plain.diagnostics)
    for key, value in plain.diagnostics.items():
        np.testing.assert_allclose(fast.diagnostics[key], value, rtol=1e-9, atol=1e-12, err_msg=key)


@pytest.mark.parametrize("robot_name", ["ur5", "panda"])
def test_base_parameters_friction_and_saturation_agree_with_the_ordinary_loop(
    robot_name: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """6 and 7 joints, base parameters, a plant with friction, torques clipped: to rounding."""
    robot = fp.load_robot(robot_name)
    rng = np.random.default_rng(3)
    a, b = 0.3 * rng.standard_normal((2, robot.nv, 2))
    traj = fp.trajectories.FourierSeries(a, b, 1.0, start=robot.neutral(), at_rest=True)
    q0, v0, _ = traj(0.0)
    results = []
    for compiled in (True, False):
        ctrl = fp.CompositeAdaptiveController(
            robot, 10.0, fp.damping_gain(robot, traj, 200.0, 1.0), 1.0, 120.0, alphas=[1.0, 0.5],
            dt=1e-3,
            theta_true=fp.BaseParameters(robot).from_standard(robot.parameters),
        )  # fmt: skip
        plant = fp.plants.PinocchioPlant(
            robot, viscous=0.5, coulomb=0.2, torque_limits=5.0, engine="compiled"
        )
        build = compiled_run.CompiledRun.build
        monkeypatch.setattr(simulator.CompiledRun, "build", build if compiled else lambda *a: None)
        results.append(fp.simulate(robot, ctrl, traj, 0.3, 1e-3, plant=plant, q0=q0, v0=v0,
                                   torque_limits=4.0, progress=False))  # fmt: skip
    assert np.max(np.abs(results[1].tau)) == pytest.approx(4.0)  # the limits were met
    _assert_close(*results, rtol=1e-9)


def test_a_run_that_diverges_in_a_compiled_stretch_stops_as_the_ordinary_loop(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The paper's gains at dt = 1.5 ms: the same SimulationDiverged, at the same step."""
    errors = []
    for compiled in (True, False):
        robot, paper = fp.load_robot("planar_2link"), fp.paper
        ctrl = fp.CompositeAdaptiveController(
            robot, paper.LAMBDA, paper.KD, paper.GAMMA, paper.LAM_F, alpha=0.7, dt=1.5e-3,
            parametrization=paper.paper_parametrization(robot), theta0=paper.THETA0,
        )  # fmt: skip
        build = compiled_run.CompiledRun.build
        monkeypatch.setattr(simulator.CompiledRun, "build", build if compiled else lambda *a: None)
        plant = fp.plants.PinocchioPlant(robot, engine="compiled")
        with pytest.raises(SimulationDiverged) as info:
            fp.simulate(robot, ctrl, paper.trajectory(), 1.0, 1.5e-3, plant=plant,
                        q0=paper.Q0, progress=False)  # fmt: skip
        errors.append(info.value)
    fast, plain = errors
    assert fast.result is not None
    assert plain.result is not None
    assert fast.result.nsteps == plain.result.nsteps
    assert fast.details["time"] == pytest.approx(plain.details["time"])


def test_a_non_finite_torque_in_a_compiled_stretch_is_reported_as_the_ordinary_loop(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """An estimate poisoned between two stretches: SimulationDiverged with the partial result."""
    errors = []
    for compiled in (True, False):
        ctrl = _paper()

        def poison(fraction: float, ctrl: Any = ctrl) -> None:
            if fraction > 0.5:
                ctrl._theta = np.full(ctrl.dim, np.inf)

        with pytest.raises(SimulationDiverged) as info:
            _simulate(ctrl, compiled, 0.1, monkeypatch, progress=poison)
        errors.append(info.value)
    fast, plain = errors
    assert fast.result is not None
    assert plain.result is not None
    assert fast.result.nsteps == plain.result.nsteps


def test_the_progress_callable_sees_the_whole_run(monkeypatch: pytest.MonkeyPatch) -> None:
    """Fractions rise to 1 through the compiled stretches."""
    seen: list[float] = []
    _simulate(_paper(), True, 0.1, monkeypatch, progress=seen.append)
    assert seen
    assert seen[-1] == pytest.approx(1.0)
    assert all(b >= a for a, b in itertools.pairwise(seen))
    assert len(seen) > 5


@pytest.mark.parametrize("case", ["pinocchio engine", "sensor", "plain trajectory"])
def test_the_ordinary_loop_runs_what_the_compiled_one_does_not_cover(
    case: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The Pinocchio engine, a sensor, a trajectory without batch rows: no compiled stretch."""
    calls = {"n": 0}

    def never(*args: Any) -> tuple[int, int]:
        calls["n"] += 1
        raise AssertionError("a compiled stretch ran")

    monkeypatch.setattr(compiled_run.CompiledRun, "run", never)
    robot = fp.load_robot("planar_2link")
    options: dict[str, Any] = {}
    if case == "pinocchio engine":
        options["plant"] = fp.plants.PinocchioPlant(robot, engine="pinocchio")
    elif case == "sensor":
        options["sensor"] = fp.sensors.Sensor(noise_q=1e-6, seed=1)
    else:
        paper_traj = fp.paper.trajectory()
        options["trajectory"] = lambda t: paper_traj(t)
    result = _simulate(_paper(), True, 0.02, monkeypatch, **options)
    assert result.complete
    assert calls["n"] == 0


class _FortranCosine(fp.trajectories.Cosine):
    """A raised cosine whose batch rows come back Fortran-ordered (strided rows)."""

    def evaluate(self, t: np.ndarray) -> Any:
        """The cosine's rows, as Fortran-ordered copies."""
        return tuple(np.asfortranarray(a) for a in super().evaluate(t))


def test_strided_trajectory_rows_run_in_the_same_compiled_kernel(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Rows of another memory layout are made contiguous: the same kernel, the same run."""
    paper = fp.paper
    strided = _FortranCosine(paper.TRAJECTORY_AMPLITUDE, paper.TRAJECTORY_FREQUENCY)
    plain = fp.trajectories.Cosine(paper.TRAJECTORY_AMPLITUDE, paper.TRAJECTORY_FREQUENCY)
    assert not strided(np.linspace(0.0, 1.0, 4))[0].flags.c_contiguous
    _simulate(_paper(), True, 0.02, monkeypatch, trajectory=plain)  # compiled once at most
    before = len(compiled_run.run_steps.signatures)
    fast = _simulate(_paper(), True, 0.05, monkeypatch, trajectory=strided)
    reference = _simulate(_paper(), False, 0.05, monkeypatch, trajectory=plain)
    _assert_close(fast, reference)
    assert len(compiled_run.run_steps.signatures) == before
