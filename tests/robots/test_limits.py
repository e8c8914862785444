"""Tests for fracpin.robots.limits."""

from __future__ import annotations

import numpy as np
import pytest

from fracpin.errors import DimensionError, TrajectoryError
from fracpin.robots.limits import JointLimits
from fracpin.trajectories import Cosine
from fracpin.trajectories.joint_trajectory import check_limits


def test_joint_limits_from_plain_values():
    """JointLimits accepts scalars and lists, broadcasts them, and names joints #j by default."""
    limits = JointLimits(lower=-1.0, upper=[1.0, 2.0], velocity=3.0, acceleration=np.inf)
    np.testing.assert_allclose(limits.lower, [-1.0, -1.0])
    with pytest.raises(TrajectoryError, match="#1"):
        check_limits(Cosine(amplitude=[0.1, 1.5], frequency=0.1), limits)
    with pytest.raises(DimensionError):
        JointLimits(lower=[0.0, 0.0], upper=[1.0, 1.0, 1.0], velocity=1.0, acceleration=1.0)
