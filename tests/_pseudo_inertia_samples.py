"""Random physically consistent standard parameters for the natural-gain tests."""

from __future__ import annotations

import numpy as np

from fracpin.regressors.pseudo_inertia import parameters_of_pseudo_inertia


def consistent_parameters(rng: np.random.Generator, nbodies: int) -> np.ndarray:
    """Random strictly consistent standard parameters: J = L L^T + 0.1 I per body."""
    out = []
    for _ in range(nbodies):
        L = rng.standard_normal((4, 4))
        out.append(parameters_of_pseudo_inertia(L @ L.T + 0.1 * np.eye(4)))
    return np.concatenate(out)
