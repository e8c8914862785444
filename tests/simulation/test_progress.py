"""Tests of fracpin.simulation.progress: the progress bar of one simulation, or its callback."""

from __future__ import annotations

from _sim_helpers import PD, planar_2link, sine_traj
from fracpin.simulation.simulator import simulate


def test_progress_callback_and_silence(capsys):
    """A callable progress gets fractions up to 1; progress=False writes nothing."""
    seen: list[float] = []
    simulate(planar_2link(), PD(2), sine_traj, 0.5, 1e-3, progress=seen.append)
    assert seen[-1] == 1.0
    assert seen == sorted(seen)
    assert len(seen) > 10
    simulate(planar_2link(), PD(2), sine_traj, 0.1, 1e-3, progress=False)
    assert capsys.readouterr().err == ""
    simulate(planar_2link(), PD(2), sine_traj, 0.1, 1e-3, progress=True)
    assert "100.0%" in capsys.readouterr().err
