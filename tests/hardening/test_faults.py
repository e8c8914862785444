"""Runtime faults across modules: an unreachable viewer does not stop a run; CLI error paths.

The per-module fault tests live with their modules (divergence in
simulation/test_simulator.py, NaN samples in controllers/test_*.py, the viewer's own
ViewerError in test_viz.py); here are the ones that cross module lines.
"""

from __future__ import annotations

import socket
from pathlib import Path

import numpy as np
import pytest

import fracpin as fp
from fracpin.cli import main


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def test_simulation_goes_on_when_the_viewer_is_unreachable(tmp_path: Path) -> None:
    """A viewer with no server raises ViewerError; the run and its result file are unaffected."""
    from fracpin.viz import MeshcatViewer

    robot = fp.load_robot("planar_2link")
    viewer = None
    try:
        viewer = MeshcatViewer(robot, zmq_url=f"tcp://127.0.0.1:{free_port()}", timeout=0.3)
    except fp.ViewerError as exc:
        message = str(exc)
    assert viewer is None
    assert "server" in message
    controller = fp.ComputedTorqueController(robot, Lambda=20.0, KD=10.0)
    trajectory = fp.trajectories.Cosine([0.3, 0.2], 1.0)
    result = fp.simulate(robot, controller, trajectory, 0.2, 1e-3, progress=False)
    assert result.complete
    assert np.abs(result.tracking_error).max() < 1e-2
    loaded = fp.SimulationResult.load(result.save(tmp_path / "run.npz"))
    assert np.array_equal(loaded.q, result.q)


def test_cli_unexpected_error_is_one_line_exit_1(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """A bug inside a command (non-fracpin exception) is one 'internal error' line, exit 1."""
    from fracpin.cli import robots

    def broken(args: object) -> int:
        raise ZeroDivisionError("division by zero")

    monkeypatch.setattr(robots, "run", broken)
    assert main(["robots"]) == 1
    err = capsys.readouterr().err
    assert err.strip().splitlines() == [
        "fracpin robots: internal error: ZeroDivisionError: division by zero"
        " (please report it; --debug shows the traceback)"
    ]
    assert main(["robots", "--debug"]) == 1
    assert "Traceback" in capsys.readouterr().err


def test_cli_keyboard_interrupt_anywhere_in_a_command_is_130(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """Ctrl-C raised anywhere in a command's run gives exit 130 and one 'interrupted' line."""
    from fracpin.cli import robots

    def interrupted(args: object) -> int:
        raise KeyboardInterrupt

    monkeypatch.setattr(robots, "run", interrupted)
    assert main(["robots"]) == 130
    assert capsys.readouterr().err.strip() == "fracpin robots: interrupted"


def test_cli_os_error_is_a_one_line_error_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """An OSError that a command did not wrap (file in the way) is one error line, exit 2."""
    blocker = tmp_path / "file"
    blocker.write_text("x")
    code = main(
        [
            "view",
            "--robot",
            "planar_2link",
            "--no-browser",
            "--quiet",
            "--html",
            f"{blocker}/a.html",
        ]
    )
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("fracpin view: error:")
    assert str(blocker) in lines[0]
