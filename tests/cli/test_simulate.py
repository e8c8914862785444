"""Tests for ``fracpin simulate``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import fracpin as fp
from fracpin import cli
from fracpin.robots.chain import chain_urdf
from fracpin.studies.experiment_file import read_experiment_file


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


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["--robot", "no_such_robot"], "no_such_robot"),
        (["--robot", "missing/arm.urdf"], "no such URDF file"),
        (["--robot", "ur5", "--alpha", "1.5"], "alpha"),
        (["--robot", "ur5", "--duration", "-1"], "duration"),
        (["--robot", "ur5", "--alphas", "1,x"], "alphas"),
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


SIM_FILE = """[experiment]
trajectory = "paper"
gain = "constant"
duration = 0.2
dt = 1e-3
Gamma = [1.0, 0.5, 0.5, 0.2]
"""


def test_config_flags_override_and_record_the_experiment(tmp_path: Path) -> None:
    """Flags override the file; the run records the full experiment and re-runs from it."""
    file = tmp_path / "e.toml"
    file.write_text(SIM_FILE)
    out = tmp_path / "a"
    args = ["--out", str(out), "--no-figures", "--quiet"]
    assert (
        cli.main(["simulate", "--config", str(file), "--alpha", "0.7", "--lam-f", "90", *args]) == 0
    )
    recorded = read_experiment_file(out / "experiment.toml").experiment
    assert (recorded.alpha, recorded.lam_f, recorded.Gamma) == (0.7, 90.0, (1.0, 0.5, 0.5, 0.2))
    summary = json.loads((out / "summary.json").read_text())
    assert summary["experiment"] == recorded.to_dict()
    assert {"param_error", "tracking_rms", "held_out_torque"} <= set(summary["window"])
    first = fp.SimulationResult.load(out / "result.npz")
    assert first.metadata["experiment"] == recorded.to_dict()
    again = tmp_path / "b"
    assert cli.main(["simulate", "--config", str(out / "experiment.toml"), "--out", str(again),
                     "--no-figures", "--quiet"]) == 0  # fmt: skip
    np.testing.assert_array_equal(fp.SimulationResult.load(again / "result.npz").theta, first.theta)


def test_bad_flag_or_key_exits_2(tmp_path: Path, capsys) -> None:
    """A bad flag value or file key is a one-line error naming it; no robot nor config is one."""
    file = tmp_path / "e.toml"
    file.write_text(SIM_FILE + "lamf = 3.0\n")
    assert cli.main(["simulate", "--config", str(file)]) == 2
    assert "unknown key 'lamf'" in capsys.readouterr().err
    assert cli.main(["simulate", "--robot", "planar_2link", "--Gamma", "1,x"]) == 2
    assert "--Gamma must be comma-separated numbers" in capsys.readouterr().err
    assert cli.main(["simulate", "--robot", "planar_2link", "--alpha", "2"]) == 2
    assert "alpha must be a number in (0, 1]" in capsys.readouterr().err
    assert cli.main(["simulate"]) == 2
    assert "give --robot" in capsys.readouterr().err
