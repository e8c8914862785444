"""Tests for fracpin.robots.chain."""

from __future__ import annotations

import numpy as np
import pytest

from fracpin.errors import ParameterError
from fracpin.robots.chain import chain_robot, chain_urdf


@pytest.mark.parametrize("n", [1, 2, 5])
def test_chain_has_n_revolute_joints_with_limits(n):
    """chain_robot(N) loads N revolute joints with the URDF's limits and gravity."""
    robot = chain_robot(n, position_limit=2.0, velocity_limit=1.5)
    assert robot.nq == robot.nv == n
    assert robot.name == f"chain_{n}"
    np.testing.assert_allclose(robot.lower_limits, -2.0)
    np.testing.assert_allclose(robot.upper_limits, 2.0)
    np.testing.assert_allclose(robot.velocity_limits, 1.5)
    np.testing.assert_allclose(robot.model.gravity.linear, [0.0, 0.0, -9.81])


def test_chain_masses_decay():
    """Link masses follow mass * decay**i."""
    robot = chain_robot(4, mass=2.0, mass_decay=0.5)
    masses = robot.parameters[0::10]
    np.testing.assert_allclose(masses, 2.0 * 0.5 ** np.arange(4), rtol=1e-6)


def test_chain_axes_alternate_and_gravity_acts():
    """Joint axes alternate z, y, so gravity loads every y joint but not the first z joint."""
    robot = chain_robot(4)
    g = robot.gravity(np.zeros(4) + 0.3)
    assert abs(g[0]) < 1e-9
    assert abs(g[1]) > 0.1
    assert 'axis xyz="0 1 0"' in chain_urdf(2)


@pytest.mark.parametrize("bad", [0, -1, 2.5, True])
def test_chain_rejects_bad_sizes(bad):
    """A non-integer or non-positive number of joints is a ParameterError."""
    with pytest.raises(ParameterError):
        chain_urdf(bad)
