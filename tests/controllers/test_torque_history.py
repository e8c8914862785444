"""Tests of fracpin.controllers.torque_history: a delayed state paired with its torque."""

from __future__ import annotations

import numpy as np
import pytest

import fracpin as fp
from fracpin.controllers.torque_history import TorqueHistory


@pytest.mark.parametrize("delay", [0, 1, 3])
def test_paired_is_the_torque_of_delay_plus_one_updates_ago(delay):
    """After update n the torque paired with the next (delayed) sample is tau_{n - delay}."""
    history = TorqueHistory(2, delay)
    paired = []
    for n in range(8):
        paired.append(history.paired())
        history.push(np.full(2, float(n)))
    for n, tau in enumerate(paired):
        if n < delay + 1:
            assert tau is None
        else:
            np.testing.assert_array_equal(tau, np.full(2, float(n - delay - 1)))


def test_replace_last_takes_the_applied_torque_and_copies():
    """replace_last overwrites the newest command with a copy of what was applied."""
    history = TorqueHistory(2, 1)
    command = np.array([9.0, -9.0])
    history.push(command)
    command[:] = 0.0  # the caller reuses its buffer
    applied = np.array([3.0, -3.0])
    history.replace_last(applied)
    applied[:] = 0.0
    history.push(np.zeros(2))
    np.testing.assert_array_equal(history.paired(), [3.0, -3.0])
    history.reset()
    assert history.paired() is None


def test_bad_use_is_named():
    """A negative delay, a wrong size, or a report before any command raise FracpinErrors."""
    with pytest.raises(fp.ParameterError, match="delay"):
        TorqueHistory(2, -1)
    history = TorqueHistory(2)
    with pytest.raises(fp.ParameterError, match="before the first update"):
        history.replace_last([1.0, 2.0])
    history.push(np.zeros(2))
    with pytest.raises(fp.DimensionError):
        history.replace_last([1.0, 2.0, 3.0])
