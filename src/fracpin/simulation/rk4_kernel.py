r"""Compiled (numba) arithmetic of one classical RK4 step on a vector space.

The forward dynamics stays Pinocchio's (``aba``, called from Python); what is
compiled is the array arithmetic between its four calls, so that a step is
four ``aba`` calls and four small compiled calls, with preallocated stage
arrays, instead of some twenty NumPy operations:

.. math::

    k_i = (v_i, a_i),\quad (q_{i+1}, v_{i+1}) = (q, v) + c_i h\,k_i,\quad
    (q, v)^+ = (q, v) + \tfrac h6 (k_1 + 2k_2 + 2k_3 + k_4).
"""

from __future__ import annotations

import numba

from ..types import FloatArray


@numba.njit("void(f8[:], f8[:], f8[:], f8[:], f8, f8[::1], f8[::1])", cache=True, nogil=True)
def rk4_stage(
    q: FloatArray,
    v: FloatArray,
    dq: FloatArray,
    dv: FloatArray,
    step: float,
    q_stage: FloatArray,
    v_stage: FloatArray,
) -> None:
    """``q_stage = q + step * dq`` and ``v_stage = v + step * dv``."""
    for i in range(q.size):
        q_stage[i] = q[i] + step * dq[i]
        v_stage[i] = v[i] + step * dv[i]


@numba.njit(
    "void(f8[:], f8[:], f8[:, ::1], f8[:], f8[:], f8[:], f8[:], f8[::1], f8[::1], f8[::1])",
    cache=True,
    nogil=True,
)
def rk4_combine(
    q: FloatArray,
    v: FloatArray,
    velocities: FloatArray,
    a1: FloatArray,
    a2: FloatArray,
    a3: FloatArray,
    a4: FloatArray,
    weights: FloatArray,
    q_next: FloatArray,
    v_next: FloatArray,
) -> None:
    """The RK4 update: ``x + sum_i weights[i] k_i`` with ``velocities = (v2, v3, v4)``.

    Args:
        q: Configuration at the step's start ``(n,)``.
        v: Velocity at the step's start ``(n,)``.
        velocities: Stage velocities ``v2, v3, v4`` ``(3, n)``.
        a1: Stage acceleration 1 ``(n,)``.
        a2: Stage acceleration 2 ``(n,)``.
        a3: Stage acceleration 3 ``(n,)``.
        a4: Stage acceleration 4 ``(n,)``.
        weights: ``h/6 * (1, 2, 2, 1)``.
        q_next: Written, the configuration after the step ``(n,)``.
        v_next: Written, the velocity after the step ``(n,)``.
    """
    w0, w1, w2, w3 = weights[0], weights[1], weights[2], weights[3]
    for i in range(q.size):
        q_next[i] = q[i] + (
            w0 * v[i] + w1 * velocities[0, i] + w2 * velocities[1, i] + w3 * velocities[2, i]
        )
        v_next[i] = v[i] + (w0 * a1[i] + w1 * a2[i] + w2 * a3[i] + w3 * a4[i])


__all__ = ["rk4_combine", "rk4_stage"]
