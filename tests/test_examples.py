"""Every script in examples/ runs to completion (short duration, no browser, no waiting)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import fracpin
from _urdf_samples import MASSLESS_LINK_ARM
from fracpin.robots.catalog import robot_urdf_path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"

# script -> (FRACPIN_EXAMPLE_DURATION [s], text its output must contain)
CASES = {
    "paper_case_study.py": ("0.2", "theta4"),
    "custom_urdf.py": ("0.5", "base parameters"),
    "own_control_loop.py": ("0.3", "torque clipped on 0 steps"),
    "own_simulator.py": ("0.3", "closed-form 2-link"),
    "filter_signal.py": ("1.0", "0.50"),
    "meshcat_view.py": ("0.2", "paper_arm.html"),
    "identify_then_adapt.py": ("4.0", "adaptive run"),
}


def test_every_example_is_tested() -> None:
    """Each examples/*.py script has a case here."""
    assert sorted(p.name for p in EXAMPLES.glob("*.py")) == sorted(CASES)


@pytest.mark.slow
@pytest.mark.parametrize("script", sorted(CASES))
def test_example_runs(script: str, tmp_path: Path) -> None:
    """The script exits 0 and prints what it promises, writing only under its output folder."""
    duration, expected = CASES[script]
    env = dict(
        os.environ,
        FRACPIN_EXAMPLE_DURATION=duration,
        FRACPIN_EXAMPLE_OUT=str(tmp_path / "out"),
        FRACPIN_NO_BROWSER="1",
        MPLBACKEND="Agg",
    )
    run = subprocess.run(
        [sys.executable, str(EXAMPLES / script)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        stdin=subprocess.DEVNULL,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    assert expected in run.stdout
    assert {p.name for p in tmp_path.iterdir()} <= {"out"}


@pytest.mark.slow
@pytest.mark.parametrize("arm", ["kinova", "massless_link"])
def test_custom_urdf_runs_on_continuous_joints_and_massless_links(arm: str, tmp_path: Path) -> None:
    """custom_urdf.py on an arm with continuous joints, and on one with a massless link."""
    if arm == "kinova":
        urdf = robot_urdf_path("kinova")
    else:
        urdf = tmp_path / "arm.urdf"
        urdf.write_text(MASSLESS_LINK_ARM)
    source = str(Path(fracpin.__file__).resolve().parents[1])  # the fracpin under test
    env = dict(os.environ, FRACPIN_EXAMPLE_DURATION="0.3", MPLBACKEND="Agg", PYTHONPATH=source)
    run = subprocess.run(
        [sys.executable, str(EXAMPLES / "custom_urdf.py"), str(urdf)],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
        stdin=subprocess.DEVNULL,
    )
    assert run.returncode == 0, run.stderr[-2000:]
    assert "base parameters" in run.stdout
    assert ("rad or m" in run.stdout) == (arm == "massless_link")  # a prismatic joint: m
