"""Tests for ``fracpin identify``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import fracpin as fp
from _ident_logs import inverse_dynamics_log
from fracpin import cli


@pytest.fixture(autouse=True)
def _only_identify(monkeypatch):
    # keep these tests independent of the other sub-commands' modules
    monkeypatch.setattr(cli, "COMMANDS", {"identify": "identify"})


def _csv(path: Path, log: dict, names: list[str]) -> Path:
    header = ["t"] + [f"q_{n}" for n in names] + [f"tau_{n}" for n in names]
    data = np.column_stack([log["t"], log["q"], log["tau"]])
    np.savetxt(path, data, delimiter=",", header=",".join(header), comments="")
    return path


def test_identify_writes_every_file(tmp_path: Path, capsys) -> None:
    """Fracpin identify LOG --robot NAME --out DIR writes the URDF, JSON, report and figure."""
    robot = fp.load_robot("planar_2link_vertical")
    log = inverse_dynamics_log(robot, 2.0, viscous=[0.2, 0.1])
    path = _csv(tmp_path / "log.csv", log, robot.joint_names)
    out = tmp_path / "out"
    code = cli.main(
        [
            "identify",
            str(path),
            "--robot",
            "planar_2link_vertical",
            "--out",
            str(out),
            "--friction",
            "viscous",
            "--armature",
            "known",
            "--torque",
            "sampled",
        ]
    )
    assert code == 0
    for name in ("identified.urdf", "parameters.json", "report.md", "validation.png"):
        assert (out / name).is_file()
    document = json.loads((out / "parameters.json").read_text())
    np.testing.assert_allclose(document["viscous"], [0.2, 0.1], rtol=1e-2)
    assert "held-out" in capsys.readouterr().out


def test_unknown_joint_exits_2_naming_it(tmp_path: Path, capsys) -> None:
    """A log for another robot exits with code 2 and names the joint."""
    robot = fp.load_robot("planar_2link_vertical")
    log = inverse_dynamics_log(robot, 0.5)
    path = _csv(tmp_path / "log.csv", log, ["joint1", "wrist"])
    code = cli.main(
        ["identify", str(path), "--robot", "planar_2link_vertical", "--out", str(tmp_path / "out")]
    )
    assert code == 2
    assert "wrist" in capsys.readouterr().err
