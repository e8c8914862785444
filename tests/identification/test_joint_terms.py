"""Tests of fracpin.identification.joint_terms: friction and armature columns."""

from __future__ import annotations

import numpy as np
import pytest

from fracpin.errors import ParameterError
from fracpin.identification.joint_terms import JointTerms


def test_columns_are_diagonal_blocks() -> None:
    """Each term is one diagonal block: viscous v, Coulomb sign(v), armature a."""
    terms = JointTerms(["a", "b"], "viscous+coulomb", armature=True)
    v, a = np.array([0.5, -2.0]), np.array([3.0, 4.0])
    Y = terms.columns(v, a)
    expected = np.zeros((2, 6))
    expected[[0, 1], [0, 1]] = v
    expected[[0, 1], [2, 3]] = np.tanh(v / 0.01)
    expected[[0, 1], [4, 5]] = a
    np.testing.assert_array_equal(Y, expected)
    assert terms.names == [
        "a.viscous",
        "b.viscous",
        "a.coulomb",
        "b.coulomb",
        "a.armature",
        "b.armature",
    ]


def test_held_inputs_are_trapezoid_and_difference() -> None:
    """Held over a period: mean velocity, mean sign, velocity difference over dt."""
    terms = JointTerms(["a"], "viscous+coulomb", armature=True)
    v = np.array([[1.0], [-1.0], [-3.0]])
    held = terms.held_inputs(v, 0.5)
    np.testing.assert_allclose(held[:, 0, 0], [0.0, -2.0])
    np.testing.assert_allclose(held[:, 0, 1], [0.0, -1.0])
    np.testing.assert_allclose(held[:, 0, 2], [-4.0, -4.0])


def test_split_fills_missing_terms_with_zeros() -> None:
    """Split gives every kind; the ones not identified are zero."""
    terms = JointTerms(["a", "b"], "viscous", armature=False)
    parts = terms.split(np.array([1.0, 2.0]))
    np.testing.assert_array_equal(parts["viscous"], [1.0, 2.0])
    np.testing.assert_array_equal(parts["coulomb"], [0.0, 0.0])


def test_unknown_friction_model_is_refused() -> None:
    """A friction name outside the models raises ParameterError listing them."""
    with pytest.raises(ParameterError, match="viscous\\+coulomb"):
        JointTerms(["a"], "stribeck", armature=False)
