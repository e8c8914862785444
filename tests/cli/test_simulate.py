"""Tests for ``fracpin simulate``."""

from __future__ import annotations

import json

import numpy as np
import pytest

import fracpin as fp
from fracpin import cli
from fracpin.robots.chain import chain_urdf


@pytest.fixture(autouse=True)
def _only_nrobot_commands(monkeypatch):
    # keep these tests independent of the other sub-commands' modules
    monkeypatch.setattr(cli, "COMMANDS", {"simulate": "simulate", "robots": "robots"})


@pytest.mark.slow
def test_simulate_end_to_end_writes_promised_files(tmp_path, capsys):
    """A short run exits 0 and writes the result, the four figures and the summary."""
    out = tmp_path / "run"
    code = cli.main(
        ["simulate", "--robot", "planar_2link_vertical", "--duration", "1.0", "--dt", "1e-3",
         "--alphas", "1,0.7", "--out", str(out)]
    )  # fmt: skip
    assert code == 0
    text = capsys.readouterr().out
    figures = [f"{n}.{ext}" for n in ("parameter_error", "parameters", "tracking", "torques",
                                                   "excitation")
               for ext in ("png", "svg")]  # fmt: skip
    promised = ["result.npz", *figures, "summary.json"]
    for name in promised:
        assert (out / name).is_file(), name
        assert str(out / name) in text
    summary = json.loads((out / "summary.json").read_text())
    assert summary["parameter_error_final"] < summary["parameter_error_initial"]
    result = fp.SimulationResult.load(out / "result.npz")
    assert result.t[-1] == pytest.approx(1.0)
    assert np.all(np.isfinite(result.theta))


@pytest.mark.slow
def test_simulate_urdf_path_cosine_quiet(tmp_path, capsys):
    """A URDF path with the cosine trajectory and --quiet runs silently to exit 0."""
    urdf = tmp_path / "chain.urdf"
    urdf.write_text(chain_urdf(2))
    out = tmp_path / "run"
    code = cli.main(
        ["simulate", "--robot", str(urdf), "--duration", "0.5", "--trajectory", "cosine",
         "--out", str(out), "--no-figures", "--quiet"]
    )  # fmt: skip
    assert code == 0
    assert capsys.readouterr().out == ""
    assert (out / "result.npz").is_file()
    assert (out / "summary.json").is_file()


@pytest.mark.slow
def test_simulate_identifies_friction_and_armature(tmp_path, capsys):
    """--friction viscous+coulomb --armature identify: the run adapts them and records both."""
    out = tmp_path / "run"
    code = cli.main(
        ["simulate", "--robot", "planar_2link_vertical", "--duration", "0.5", "--trajectory",
         "cosine", "--friction", "coulomb+viscous", "--armature", "identify", "--out", str(out),
         "--no-figures", "--quiet"]
    )  # fmt: skip
    assert code == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["friction"] == "viscous+coulomb"
    assert summary["armature"] == "identify"
    result = fp.SimulationResult.load(out / "result.npz")
    assert result.metadata["friction"] == "viscous+coulomb"
    base = fp.BaseParameters(fp.load_robot("planar_2link_vertical"), friction="viscous")
    assert result.theta.shape[1] > base.dim  # Coulomb and armature columns too


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--robot", "no_such_robot"], "no_such_robot"),
        (["--robot", "missing/arm.urdf"], "no such URDF file"),
        (["--robot", "ur5", "--alpha", "1.5"], "alpha"),
        (["--robot", "ur5", "--duration", "-1"], "duration"),
        (["--robot", "ur5", "--alphas", "1,x"], "alphas"),
        (["--robot", "ur5", "--plant-friction", "1.0"], "plant-friction"),
        (["--robot", "ur5", "--noise", "1e-4,x"], "noise"),
        (["--robot", "ur5", "--plant-armature", "0.1,0.2"], "plant_armature"),
        (["--robot", "ur5", "--delay", "-1"], "delay"),
        (["--robot", "ur5", "--velocity", "differentiated", "--noise", "0,1e-3"], "noise_v"),
        (["--robot", "ur5", "--friction", "dry"], "friction"),
    ],
)
def test_simulate_bad_input_exit_2_one_line(argv, needle, capsys, tmp_path):
    """A bad robot, path or option gives exit code 2 and a one-line error, no traceback."""
    code = cli.main(["simulate", *argv, "--out", str(tmp_path / "x")])
    assert code == 2
    err = capsys.readouterr().err
    assert needle in err
    assert "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


def test_simulate_help_has_examples(capsys):
    """--help exits 0 and shows examples."""
    assert cli.main(["simulate", "--help"]) == 0
    assert "examples:" in capsys.readouterr().out


@pytest.mark.slow
def test_simulate_reports_missing_urdf_limits(tmp_path, capsys):
    """A URDF joint without a velocity limit is named in a one-line warning; the run goes on."""
    urdf = tmp_path / "chain.urdf"
    urdf.write_text(chain_urdf(2).replace('velocity="2.5"', 'velocity="0"', 1))
    code = cli.main(
        ["simulate", "--robot", str(urdf), "--duration", "0.2", "--out", str(tmp_path / "run"),
         "--no-figures"]
    )  # fmt: skip
    assert code == 0
    err = capsys.readouterr().err
    assert "warning:" in err
    assert "velocity: joint_1" in err


@pytest.mark.slow
def test_simulate_real_arm_options_are_recorded(tmp_path, capsys):
    """--plant mujoco, friction, armature, noise, delay, torque limits: run and in the metadata."""
    pytest.importorskip("mujoco")
    out = tmp_path / "run"
    code = cli.main(
        ["simulate", "--robot", "planar_2link_vertical", "--duration", "0.5", "--trajectory",
         "cosine", "--plant", "mujoco", "--plant-friction", "0.2,0.1", "--plant-armature",
         "0.01,0.02", "--noise", "1e-5,1e-4", "--delay", "1", "--torque-limits", "--out",
         str(out), "--no-figures", "--quiet"]
    )  # fmt: skip
    assert code == 0
    result = fp.SimulationResult.load(out / "result.npz")
    conditions = result.metadata["conditions"]
    assert conditions["plant"] == "mujoco"
    assert conditions["plant_friction"] == [0.2, 0.1]
    assert conditions["plant_armature"] == [0.01, 0.02]
    assert conditions["noise"] == [1e-5, 1e-4]
    assert conditions["delay"] == 1
    assert conditions["torque_limits"] is True
    settings = result.metadata["plant_settings"]
    assert settings["kind"] == "mujoco"
    assert settings["damping"] == [0.2, 0.2]
    assert settings["frictionloss"] == [0.1, 0.1]
    assert settings["timestep"] == pytest.approx(2e-4)
    assert result.metadata["sensor"]["delay"] == 1
    assert result.metadata["controller"]["delay"] == 1
    assert "q_measured" in result.extras
    summary = json.loads((out / "summary.json").read_text())
    assert summary["conditions"] == conditions
