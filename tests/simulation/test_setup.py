"""Tests for fracpin.simulation.setup: the checks simulate makes before it allocates or runs."""

from __future__ import annotations

import pytest

from _sim_helpers import PD, hold, pendulum
from fracpin.errors import ParameterError
from fracpin.simulation.setup import physical_memory, recording_bytes
from fracpin.simulation.simulator import simulate


def test_duration_shorter_than_dt_is_refused():
    """Duration < dt is a ParameterError naming both, not a run of zero steps."""
    robot = pendulum()
    with pytest.raises(ParameterError, match=r"duration = 2 s is shorter than .* dt = 5 s"):
        simulate(robot, PD(1), hold([0.1], 1), duration=2.0, dt=5.0, progress=False)
    run = simulate(robot, PD(1), hold([0.1], 1), duration=0.01, dt=0.01, progress=False)
    assert len(run.t) == 2  # one period: one step


def test_a_run_too_long_to_record_is_refused_before_allocating():
    """Duration = 1e9 s at 1 kHz names the memory it needs and the longest duration that fits."""
    total = physical_memory()
    assert total is not None
    assert total > 0
    with pytest.raises(ParameterError, match=r"recording them needs about .* GB") as info:
        simulate(pendulum(), PD(1), hold([0.1], 1), duration=1e9, dt=1e-3, progress=False)
    longest = float(info.value.expected.split()[1])
    assert recording_bytes(round(longest / 1e-3), 1, 1, 2) <= total // 2 * 1.01
    assert recording_bytes(10**12, 1, 1, 2) > total
