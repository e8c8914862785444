"""Tests for the tuning search space."""

from __future__ import annotations

import numpy as np
import pytest

from fracpin import paper
from fracpin.errors import ExperimentFileError
from fracpin.studies.experiment_file import ExperimentConfig
from fracpin.studies.search_space import Dimension, SearchSpace

BASE = ExperimentConfig.from_mapping({"trajectory": "paper", "gain": "constant"})
OWN = {"Gamma": np.diag(paper.GAMMA), "Lambda": paper.LAMBDA, "KD": paper.KD, "lam_f": 120.0}


def test_dimension_maps_unit_interval_to_bounds() -> None:
    """U = 0, 1/2, 1 give low, the (geometric) middle and high; unit() inverts value()."""
    lin = Dimension("lam_f", None, 10.0, 30.0, False, False)
    log = Dimension("lam_f", None, 1e-3, 10.0, True, False)
    assert [lin.value(u) for u in (0.0, 0.5, 1.0)] == [10.0, 20.0, 30.0]
    assert log.value(0.5) == pytest.approx(0.1)
    for u in (0.0, 0.25, 0.9, 1.0):
        assert log.unit(log.value(u)) == pytest.approx(u)
    assert log.unit(1e6) == 1.0
    assert lin.unit(-5.0) == 0.0


def test_per_element_scales_the_own_vector() -> None:
    """A per-element Γ scale has one coordinate per parameter and multiplies the printed Γ."""
    space = SearchSpace(
        {"Gamma": {"scale_low": 1e-4, "scale_high": 10.0, "log": True, "per_element": True},
         "lam_f": {"low": 60.0, "high": 240.0, "log": True}},
        BASE, OWN,
    )  # fmt: skip
    assert space.names == [f"Gamma_scale[{i}]" for i in range(4)] + ["lam_f"]
    u = space.start()
    assert u[:4] == pytest.approx([0.8] * 4)  # factor 1 on a log scale from 1e-4 to 10
    assert u[4] == pytest.approx(0.5)  # lam_f = 120 is the geometric middle of 60
    assert 240
    values = space.values(u)
    assert values["Gamma"] == pytest.approx(list(np.diag(paper.GAMMA)))
    assert values["lam_f"] == pytest.approx(120.0)
    u[1] = 0.0
    assert space.experiment(u).Gamma[1] == pytest.approx(1e-4 * paper.GAMMA[1, 1])


def test_common_scale_is_one_coordinate() -> None:
    """per_element = false gives a single factor for the whole vector."""
    space = SearchSpace({"Gamma": {"scale_low": 1e-3, "scale_high": 1e1}}, BASE, OWN)
    assert space.names == ["Gamma_scale"]
    values = space.values(np.array([0.25]))
    np.testing.assert_allclose(values["Gamma"], 0.01 * np.diag(paper.GAMMA))


@pytest.mark.parametrize(
    ("tables", "message"),
    [
        ({}, "no \\[tune\\] table"),
        ({"gain": {"low": 0.0, "high": 1.0}}, "not a number"),
        ({"lam_f": 3.0}, "must be a table"),
        ({"lam_f": {"low": 10.0, "high": 5.0}}, "low < high"),
        ({"lam_f": {"low": 10.0, "hgh": 50.0}}, "unknown bound 'hgh'"),
        ({"lam_f": {"low": 0.0, "high": 5.0, "log": True}}, "low > 0"),
        ({"Gamma": {"scale_low": 1e-3, "scale_high": 1.0, "per_element": 1}}, "true or false"),
        ({"alpha": {"low": 0.5, "high": 1.5}}, "alpha must be"),
    ],
)
def test_bad_tables_are_named(tables: dict, message: str) -> None:
    """A bad [tune] entry is refused with the key and what would be right."""
    with pytest.raises(ExperimentFileError, match=message):
        SearchSpace(tables, BASE, OWN)


def test_full_matrix_default_cannot_be_scaled_per_element() -> None:
    """A per-element scale of a full-matrix default K_D asks for an explicit K_D."""
    own = {**OWN, "KD": np.array([[2.0, 0.5], [0.5, 1.0]])}
    with pytest.raises(ExperimentFileError, match="full matrix"):
        SearchSpace({"KD": {"scale_low": 0.1, "scale_high": 10.0, "per_element": True}}, BASE, own)
