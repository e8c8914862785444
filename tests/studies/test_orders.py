"""Tests of fracpin.studies.orders (the order study: excitation, noise gain, errors)."""

from __future__ import annotations

import numpy as np
import pytest

from fracpin.errors import ParameterError
from fracpin.studies.orders import OrderStudyConfig, run_order_study


@pytest.mark.slow
def test_tiny_study_rows_and_outputs() -> None:
    """Paper's arm, two orders, noise on/off, 0.4 s: six rows with the measures filled in."""
    cfg = OrderStudyConfig(
        robots=("planar_2link",), orders=(1.0, 0.5), paper_duration=0.4, held_out_samples=2
    )
    study = run_order_study(cfg)
    assert [(r.noise, r.label) for r in study.rows] == [
        (n, label) for n in (False, True) for label in ("α = 1", "α = 0.5", "bank")
    ]
    for row in study.rows:
        assert np.isfinite(row.pe)
        assert row.pe > 0.0
        low, mean, high = row.param_error[1], row.param_error[0], row.param_error[2]
        assert low <= mean <= high
        assert all(
            g < w for g, w in zip(row.noise_gain, row.noise_gain_without_prefilter, strict=True)
        )
    bank = study.rows[2]
    assert abs(sum(bank.alpha_share.values()) - 1.0) < 1e-12
    assert "held-out torque error" in study.markdown()
    assert study.as_dict()["rows"][0]["robot"] == "planar_2link"


def test_empty_grid_is_named() -> None:
    """An empty list of robots raises ParameterError naming it."""
    with pytest.raises(ParameterError, match="robots"):
        run_order_study(OrderStudyConfig(robots=()))
