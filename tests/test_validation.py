"""Tests of fracpin.validation.as_vector's fast path: same answers, same errors."""

from __future__ import annotations

import numpy as np
import pytest

from fracpin.errors import DimensionError, NonFiniteError
from fracpin.validation import as_vector


def test_a_good_float_vector_comes_back_as_the_same_object() -> None:
    """A finite float64 vector of the right length is returned as is (as before: np.asarray)."""
    x = np.array([1.0, -2.0, 3.0])
    assert as_vector(x, 3, "x") is x
    view = np.arange(6.0)[::2]  # strided: still the same object
    assert as_vector(view, 3, "x") is view


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_values_still_raise_and_name_the_argument(bad: float) -> None:
    """NaN or infinity anywhere gives NonFiniteError with the name and index."""
    x = np.array([1.0, bad, 3.0])
    with pytest.raises(NonFiniteError, match=r"q must be finite, but q\[1\]"):
        as_vector(x, 3, "q")


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
def test_huge_finite_values_whose_square_overflows_are_accepted() -> None:
    """The fast test's sum overflows for 1e200 (numpy warns): the full check runs, accepts it."""
    x = np.array([1e200, -1e200])
    out = as_vector(x, 2, "x")
    np.testing.assert_array_equal(out, x)


def test_wrong_shapes_and_other_types_take_the_checked_path() -> None:
    """Lists, ints and float32 are converted; wrong sizes raise DimensionError."""
    np.testing.assert_array_equal(as_vector([1, 2], 2, "v"), [1.0, 2.0])
    assert as_vector(np.array([1, 2], dtype=np.float32), 2, "v").dtype == np.float64
    with pytest.raises(DimensionError, match="v must have shape"):
        as_vector(np.zeros(3), 2, "v")
    with pytest.raises(DimensionError):
        as_vector(np.zeros((2, 1)), 2, "v")
