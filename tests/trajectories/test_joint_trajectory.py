"""Tests for fracpin.trajectories.joint_trajectory."""

from __future__ import annotations

import numpy as np
import pytest

from fracpin.errors import TrajectoryError
from fracpin.robots.limits import JointLimits
from fracpin.trajectories import Cosine
from fracpin.trajectories.joint_trajectory import Trajectory, check_limits, sample


def _limits(
    n: int, *, pos: float = np.inf, vel: float = np.inf, acc: float = np.inf
) -> JointLimits:
    return JointLimits(
        lower=np.full(n, -pos),
        upper=np.full(n, pos),
        velocity=np.full(n, vel),
        acceleration=np.full(n, acc),
        names=[f"j{i}" for i in range(n)],
    )


def test_sample_accepts_any_callable():
    """sample() evaluates a plain callable in a loop and stacks its rows."""

    def traj(t: float):
        return np.array([t, 2 * t]), np.array([1.0, 2.0]), np.zeros(2)

    assert isinstance(traj, Trajectory)
    Q, V, _ = sample(traj, [0.0, 1.0, 2.0])
    np.testing.assert_allclose(Q[:, 1], [0.0, 2.0, 4.0])
    np.testing.assert_allclose(V[:, 0], 1.0)


def test_sample_rejects_nan():
    """A callable returning NaN raises TrajectoryError naming the time."""

    def traj(t: float):
        value = np.nan if t > 0.5 else 0.0
        return np.array([value]), np.zeros(1), np.zeros(1)

    with pytest.raises(TrajectoryError, match="non-finite"):
        sample(traj, np.linspace(0, 1, 5))


@pytest.mark.parametrize(
    ("limits", "label"),
    [
        (_limits(2, pos=0.5), "upper position"),
        (_limits(2, vel=0.5), "velocity"),
        (_limits(2, acc=3.0), "acceleration"),
    ],
)
def test_check_limits_names_joint_time_and_limit(limits, label):
    """A violation raises TrajectoryError with the joint, the first time and the limit."""
    traj = Cosine(amplitude=[0.1, 0.4], frequency=0.5)
    with pytest.raises(TrajectoryError, match="j1") as info:
        check_limits(traj, limits, duration=2.0, samples=2001)
    err = info.value
    assert err.joint == "j1"
    assert err.limit == label
    assert err.value > err.bound
    # the reported time is the first sample where the limit is exceeded
    q, v, a = traj(err.time - 1e-3)
    value = {"upper position": q, "velocity": np.abs(v), "acceleration": np.abs(a)}[label][1]
    assert value <= err.bound + 1e-9 or err.time < 1e-3


def test_check_limits_passes_inside():
    """A trajectory inside every limit passes the check."""
    traj = Cosine(amplitude=[0.1, 0.2], frequency=0.5)
    traj.check_limits(_limits(2, pos=0.5, vel=1.0, acc=2.0))


def test_lower_limit_violation():
    """A negative excursion violates the lower position limit."""
    traj = Cosine(amplitude=[-0.4], frequency=1.0)
    with pytest.raises(TrajectoryError) as info:
        check_limits(traj, _limits(1, pos=0.5))
    assert info.value.limit == "lower position"
    assert info.value.value < info.value.bound
