"""Tests of fracpin.studies.case_report: the summaries of the paper's comparison."""

from __future__ import annotations

import numpy as np

from fracpin.studies.case_report import settling_time


def test_settling_time_known_answers():
    """Settling time: first time after which the error stays below the threshold."""
    t = np.arange(6.0)
    assert settling_time(t, np.array([9, 4, 6, 4, 3, 2.0]), 5.0) == 3.0
    assert settling_time(t, np.array([1, 1, 1, 1, 1, 1.0]), 5.0) == 0.0
    assert settling_time(t, np.array([9, 4, 3, 2, 1, 6.0]), 5.0) is None
