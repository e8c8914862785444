"""Tests of fracpin.simulation.divergence: where a run diverged, why, and the dt hint."""

from __future__ import annotations

import math

import numpy as np
import pytest

from _sim_helpers import PD, Torque, hold, rotor
from fracpin.errors import SimulationDiverged, TrajectoryError
from fracpin.simulation.simulator import simulate


def test_divergence_is_caught_at_its_step_with_a_dt_hint():
    """KD dt / I > 2 makes the sampled loop unstable: stopped at the right step, hint on dt."""
    robot, dt, kd = rotor(0.2), 1e-3, 500.0  # KD / I = 2500 1/s, dt * rate = 2.5
    ctrl = PD(1, kp=0.0, kd=kd)
    with pytest.raises(SimulationDiverged) as info:
        simulate(robot, ctrl, hold([0.0], 1), 10.0, dt, q0=[0.0], v0=[1.0], progress=False)
    exc = info.value
    # v_{k+1} = (1 - kd dt / I) v_k = -1.5 v_k exceeds 1e4 first at k = ceil(log(1e4)/log(1.5))
    k = math.ceil(math.log(1e4) / math.log(1.5))
    assert exc.time == pytest.approx(k * dt)
    assert exc.state_norm > 1e4
    assert "too coarse" in exc.hint
    assert "2500 1/s" in exc.hint
    assert "use dt ≤ 0.0002 s" in exc.hint
    assert "t = 0.023 s" in str(exc)
    assert k == 23
    partial = exc.result
    assert partial.complete is False
    assert partial.nsteps == k
    assert np.abs(partial.v[-1, 0]) < 1e4 <= np.abs(partial.v[-1, 0]) * 1.5


def test_nan_torque_is_a_divergence_and_nan_trajectory_a_trajectory_error():
    """A non-finite torque stops the run; blamed on the trajectory when it returned NaN."""

    class Blows(Torque):
        def update(self, t, q, v, q_d, v_d, a_d):
            return np.array([np.nan]) if t >= 0.01 else np.zeros(1)

    with pytest.raises(SimulationDiverged, match="non-finite torque") as info:
        simulate(rotor(), Blows([0.0]), hold([0.0], 1), 1.0, 1e-3, progress=False)
    assert info.value.time == pytest.approx(0.01)
    assert info.value.result.nsteps == 10

    def bad(t):
        return (np.array([np.nan if t > 0.02 else 0.0]), np.zeros(1), np.zeros(1))

    with pytest.raises(TrajectoryError, match="q_d") as info2:
        simulate(rotor(), PD(1), bad, 1.0, 1e-3, progress=False)
    assert info2.value.time == pytest.approx(0.021)
