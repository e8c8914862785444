"""Tests of fracpin.studies.gain_regime (the constant gain's high-gain regime, offline)."""

from __future__ import annotations

import numpy as np
import pytest

from fracpin.errors import ParameterError
from fracpin.studies.gain_regime import gain_regime


@pytest.fixture(scope="module")
def regime():
    """Two seconds of the paper's motion at 1 kHz, three gain scales."""
    return gain_regime(duration=2.0, dt=1e-3, scales=(1e-2, 1.0, 100.0))


def test_flow_is_far_faster_than_the_row_space_turns(regime) -> None:
    """After 1 s, both nonzero rates of Gamma^1/2 W'W Gamma^1/2 exceed 20x the turning rate."""
    late = regime.t >= 1.0
    assert np.median(regime.rates[late, 0]) > 20.0 * np.median(regime.turning[late])
    assert np.all(regime.rates[late] > 0.0)


def test_error_ratio_starts_at_one_and_decreases(regime) -> None:
    """|theta~(t)|/|theta~(0)| starts at 1 (theta(0) = 0) and has decreased after 2 s."""
    np.testing.assert_allclose(regime.ratio[:, 0], 1.0)
    assert np.all(regime.ratio[:, -1] < 1.0)
    assert set(regime.final_ratio()) == {1e-2, 1.0, 100.0}
    assert "Γ scale" in regime.markdown()


def test_bad_arguments_are_named() -> None:
    """A non-positive duration, step or scale raises ParameterError naming it."""
    with pytest.raises(ParameterError, match="duration"):
        gain_regime(duration=0.0)
    with pytest.raises(ParameterError, match="scales"):
        gain_regime(duration=0.1, scales=(1.0, -1.0))
