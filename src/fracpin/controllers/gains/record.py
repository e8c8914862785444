"""The record every adaptation gain law keeps, and what its kernels share.

A law (:mod:`.constant`, :mod:`.least_squares`, :mod:`.natural`) keeps its
state in one :data:`GainRecord`; the fields a law does not use are empty
arrays, so every law's record has the same numba type and the controller's
kernel is compiled once for all of them. ``codes`` say which law and scheme
step the record (:mod:`.step` dispatches on them).
"""

from __future__ import annotations

import numba
import numpy as np

from ...records import Record, record_type
from ...types import FloatArray
from ...validation import as_gain, positive_scalar

GainRecord = record_type(
    "GainRecord",
    ("codes", "scalars", "Gamma", "gamma", "P_inv", "P_inv0", "P_next", "midpoint", "work",
     "R_factor", "weighted", "body_weights", "extra_metric", "bounded"),
)  # fmt: skip
"""A gain law's state: ``codes`` (int64: :data:`LAW`, :data:`INTEGRATION`, :data:`STARTED`,
:data:`DIAGONAL`, :data:`ITERATIONS`), ``scalars`` (:data:`DT` [s], :data:`FORGETTING`
[1/s], :data:`BOUND`), the gain :math:`\\Gamma` and its kernel form ``gamma`` (its diagonal
as ``(1, dim)`` when diagonal), the metric :math:`P^{-1}` (and its start ``P_inv0`` and the
next one ``P_next``), the midpoint scheme's ``midpoint`` data, scratch ``work``, the factor
``R_factor`` :math:`C^T` of the weight :math:`R = CC^T` (empty: identity) and the weighted
data ``weighted``; the natural law's per-body ``body_weights``, ``extra_metric`` and the
``bounded`` columns kept >= 0."""

#: ``codes`` entries.
LAW, INTEGRATION, STARTED, DIAGONAL, ITERATIONS = 0, 1, 2, 3, 4
#: ``scalars`` entries.
DT, FORGETTING, BOUND = 0, 1, 2

#: Laws (``codes[LAW]``).
CONSTANT, LEAST_SQUARES, NATURAL, TRACKING = 0, 1, 2, 3
#: Schemes (``codes[INTEGRATION]``).
MIDPOINT, IMPLICIT_EULER = 0, 1
#: What a law's step returns.
DONE, NOT_FINITE = 0, 1


@numba.njit(cache=True)
def new_gain_record(
    codes: np.ndarray, scalars: FloatArray, Gamma: FloatArray, gamma: FloatArray,
    P_inv: FloatArray, P_inv0: FloatArray, P_next: FloatArray, midpoint: FloatArray,
    work: FloatArray, R_factor: FloatArray, weighted: FloatArray, body_weights: FloatArray,
    extra_metric: FloatArray, bounded: np.ndarray,
) -> Record:  # fmt: skip
    """A :data:`GainRecord` of these arrays (compiled constructor)."""
    return GainRecord(
        codes, scalars, Gamma, gamma, P_inv, P_inv0, P_next, midpoint, work, R_factor,
        weighted, body_weights, extra_metric, bounded,
    )  # fmt: skip


@numba.njit(cache=True, nogil=True)
def weigh(record: Record, W: FloatArray, y: FloatArray) -> tuple[FloatArray, FloatArray]:
    r"""``(C^T W, C^T y)`` with :math:`R = CC^T`: the identity-weight law's data (views).

    :math:`(C^TW)^T(C^TW) = W^TRW` and :math:`(C^TW)^T C^T(W\theta - y) = W^TR(W\theta - y)`,
    so every law runs its identity-weight step on the weighted data. Without a
    weight, ``W`` and ``y`` themselves.
    """
    C = record.R_factor
    if C.shape[0] == 0:
        return W, y
    nv, dim = W.shape
    flat = record.weighted.reshape(record.weighted.size)  # contiguous views
    CW = flat[: nv * dim].reshape((nv, dim))
    Cy = flat[nv * dim : nv * dim + nv]
    for i in range(nv):
        for a in range(dim):
            s = 0.0
            for j in range(nv):
                s += C[i, j] * W[j, a]
            CW[i, a] = s
        s = 0.0
        for j in range(nv):
            s += C[i, j] * y[j]
        Cy[i] = s
    return CW, Cy


def gain_arrays(
    Gamma: FloatArray, nv: int, dt: float, law: int, integration: int,
    R: FloatArray | None = None,
) -> dict[str, np.ndarray]:  # fmt: skip
    """The arrays of a :data:`GainRecord` for ``Gamma`` ``(dim, dim)`` (copied), by field name.

    The natural law's fields are empty; ``R``: the weight (``None``: identity).

    Raises:
        ParameterError: ``Gamma`` or ``R`` not symmetric positive definite, ``dt <= 0``.
    """
    Gamma = as_gain(Gamma, np.shape(Gamma)[0] if np.ndim(Gamma) else 1, "Gamma")
    dt = positive_scalar(dt, "dt")
    if R is not None:
        R = as_gain(R, np.shape(R)[0] if np.ndim(R) else 1, "R")
    dim = Gamma.shape[0]
    off_diagonal = Gamma - np.diag(np.diag(Gamma))
    diagonal = not np.any(off_diagonal)
    Gamma_inv = np.linalg.inv(Gamma)
    Gamma_inv = 0.5 * (Gamma_inv + Gamma_inv.T)
    width = max(nv, dim)
    rows = max(2 * dim + 2, nv + 4, 3 * nv + 4)
    factor = np.zeros((0, 0)) if R is None else np.ascontiguousarray(np.linalg.cholesky(R).T)
    return {
        "codes": np.array([law, integration, 0, int(diagonal), 0], dtype=np.int64),
        "scalars": np.array([dt, 0.0, float(np.trace(Gamma))]),
        "Gamma": np.array(Gamma, dtype=float),
        "gamma": np.ascontiguousarray(np.diag(Gamma)[None, :] if diagonal else Gamma, float),
        "P_inv": Gamma_inv.copy(),
        "P_inv0": Gamma_inv,
        "P_next": np.zeros((dim, dim)),
        "midpoint": np.zeros((2, nv + 2, width)),
        "work": np.zeros((rows, width)),
        "R_factor": factor,
        "weighted": np.zeros((nv + 1, width)),
        "body_weights": np.zeros(0),
        "extra_metric": np.zeros(0),
        "bounded": np.zeros(0, dtype=np.int64),
    }


def build_record(arrays: dict[str, np.ndarray]) -> Record:
    """A :data:`GainRecord` of :func:`gain_arrays`'s arrays (the very arrays: the law owns them)."""
    names = (
        "codes", "scalars", "Gamma", "gamma", "P_inv", "P_inv0", "P_next", "midpoint", "work",
        "R_factor", "weighted", "body_weights", "extra_metric", "bounded",
    )  # fmt: skip
    return new_gain_record(*(arrays[name] for name in names))


__all__ = [
    "BOUND",
    "CONSTANT",
    "DIAGONAL",
    "DONE",
    "DT",
    "FORGETTING",
    "IMPLICIT_EULER",
    "INTEGRATION",
    "ITERATIONS",
    "LAW",
    "LEAST_SQUARES",
    "MIDPOINT",
    "NATURAL",
    "NOT_FINITE",
    "STARTED",
    "TRACKING",
    "GainRecord",
    "build_record",
    "gain_arrays",
    "new_gain_record",
    "weigh",
]
