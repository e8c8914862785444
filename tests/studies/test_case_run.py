"""Tests of fracpin.studies.case_run: the runs of the paper's comparison."""

from __future__ import annotations

from fracpin.studies.case_run import default_runs


def test_default_runs_cover_orders_bank_and_gains():
    """Ten runs: orders 1, 0.9, 0.7, 0.5 and the bank, each with both gains, unique keys."""
    runs = default_runs()
    assert len(runs) == 10
    assert len({r.key for r in runs}) == 10
    assert {r.gain for r in runs} == {"constant", "least_squares"}
    assert runs[0].label == "α = 1 (Slotine & Li 1989)"
    assert runs[4].alphas == (1.0, 0.9, 0.7, 0.5)
    assert runs[4].key == "bank_constant"
    assert runs[7].key == "alpha0.7_least_squares"
