"""Tests of fracpin.regressors.pseudo_inertia: the linear map, its adjoint and its inverse."""

from __future__ import annotations

import numpy as np

from fracpin.regressors.pseudo_inertia import (
    PSEUDO_INERTIA_BASIS,
    parameters_of_pseudo_inertia,
    pseudo_inertia,
    pseudo_inertia_adjoint,
    pseudo_inertia_margins,
)


def test_map_is_the_sum_over_its_basis() -> None:
    """J(pi) equals sum_k pi_k J(e_k) for a random pi."""
    pi = np.random.default_rng(0).standard_normal(10)
    np.testing.assert_allclose(
        pseudo_inertia(pi), np.tensordot(pi, PSEUDO_INERTIA_BASIS, axes=1), atol=1e-15
    )


def test_adjoint_pairs_with_the_map() -> None:
    """tr(G J(pi)) equals J*(G) . pi for random symmetric G and pi."""
    rng = np.random.default_rng(1)
    pi = rng.standard_normal(10)
    A = rng.standard_normal((4, 4))
    G = A + A.T
    np.testing.assert_allclose(np.trace(G @ pseudo_inertia(pi)), pseudo_inertia_adjoint(G) @ pi)


def test_inverse_recovers_the_parameters() -> None:
    """parameters_of_pseudo_inertia inverts pseudo_inertia, also on a stack of bodies."""
    pis = np.random.default_rng(2).standard_normal((3, 10))
    Js = np.stack([pseudo_inertia(p) for p in pis])
    np.testing.assert_allclose(parameters_of_pseudo_inertia(Js), pis, atol=1e-14)


def test_basis_is_read_only() -> None:
    """The shared basis cannot be modified by a caller."""
    assert not PSEUDO_INERTIA_BASIS.flags.writeable


def test_margins_of_a_point_mass_are_zero() -> None:
    """A point mass (rank-one J) has margin 0 to rounding; a solid box a positive one."""
    point = np.zeros(10)
    point[0], point[1:4] = 1.0, [0.1, 0.2, 0.3]
    point[4:] = [0.13, -0.02, 0.10, -0.03, -0.06, 0.05]  # inertia of the point about the origin
    box = np.array([1.0, 0, 0, 0, 0.02, 0, 0.03, 0, 0, 0.04])
    margins = pseudo_inertia_margins(np.concatenate([point, box]))
    assert abs(margins[0]) < 1e-12
    assert margins[1] > 0.0
