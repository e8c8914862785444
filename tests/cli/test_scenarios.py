"""Tests for ``fracpin scenarios``."""

from __future__ import annotations

import json

import pytest

from fracpin import cli


@pytest.fixture(autouse=True)
def _only_this_command(monkeypatch):
    monkeypatch.setattr(cli, "COMMANDS", {"scenarios": "scenarios"})


def test_scenarios_prints_the_table_and_writes_it(tmp_path, capsys):
    """One robot, plant and scenario: exit 0, the Markdown table on stdout, table.md/json."""
    out = tmp_path / "table"
    code = cli.main(
        ["scenarios", "--robots", "planar_2link", "--plants", "pinocchio", "--scenarios",
         "ideal", "--duration", "0.2", "--out", str(out)]
    )  # fmt: skip
    assert code == 0
    captured = capsys.readouterr()
    lines = captured.out.strip().splitlines()
    assert len(lines) == 3
    assert lines[2].startswith("| planar_2link | pinocchio | ideal |")
    assert "held-out" in captured.err
    assert (out / "table.md").read_text().strip() == captured.out.strip()
    assert json.loads((out / "table.json").read_text())["rows"][0]["scenario"] == "ideal"


def test_unknown_scenario_exits_2(capsys):
    """A scenario that does not exist: exit code 2 and its name in a one-line error."""
    code = cli.main(["scenarios", "--robots", "planar_2link", "--scenarios", "vacuum"])
    assert code == 2
    assert "vacuum" in capsys.readouterr().err
