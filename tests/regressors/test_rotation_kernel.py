"""Tests of fracpin.regressors.rotation_kernel: the dynamics' 3 x 3 rotations."""

from __future__ import annotations

import numpy as np
import pytest

from fracpin.regressors.rotation_kernel import (
    axis_rotation,
    rotate_full,
    rotate_symmetric,
    turn_full,
    turn_symmetric,
)


@pytest.mark.parametrize(
    "axis", [(0, 0, 1), (0, 0, -1), (1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0.6, 0, -0.8)]
)
def test_the_joint_aligned_frame_turns_z_onto_the_axis(axis: tuple[float, ...]) -> None:
    """A proper rotation, exact (0 and +-1 entries) for the coordinate axes."""
    a = np.asarray(axis, dtype=float)
    rotation = axis_rotation(a)
    np.testing.assert_allclose(rotation @ [0.0, 0.0, 1.0], a, rtol=0.0, atol=1e-15)
    np.testing.assert_allclose(rotation.T @ rotation, np.eye(3), rtol=0.0, atol=1e-15)
    assert np.linalg.det(rotation) == pytest.approx(1.0, abs=1e-15)
    if np.count_nonzero(a) == 1:
        assert set(np.unique(rotation)) <= {-1.0, 0.0, 1.0}


def test_rotations_of_matrices_are_r_a_r_transposed() -> None:
    """General and z-turn forms give R A R^T; the symmetric forms keep the upper triangle."""
    rng = np.random.default_rng(0)
    R = axis_rotation(np.array([0.36, 0.48, 0.8]))
    A = rng.standard_normal((3, 3))
    S = A + A.T
    upper = (S[0, 0], S[0, 1], S[0, 2], S[1, 1], S[1, 2], S[2, 2])
    expected = R @ A @ R.T
    np.testing.assert_allclose(rotate_full(tuple(R.ravel()), tuple(A.ravel())), expected.ravel(),
                               rtol=0.0, atol=1e-14)  # fmt: skip
    rotated = R @ S @ R.T
    np.testing.assert_allclose(rotate_symmetric(tuple(R.ravel()), upper),
                               rotated[np.triu_indices(3)], rtol=0.0, atol=1e-14)  # fmt: skip
    c, s = np.cos(0.7), np.sin(0.7)
    Rz = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    np.testing.assert_allclose(turn_full(c, s, tuple(A.ravel())), (Rz @ A @ Rz.T).ravel(),
                               rtol=0.0, atol=1e-14)  # fmt: skip
    np.testing.assert_allclose(turn_symmetric(c, s, upper), (Rz @ S @ Rz.T)[np.triu_indices(3)],
                               rtol=0.0, atol=1e-14)  # fmt: skip
