"""Rotations of 3 x 3 matrices for the compiled dynamics: unrolled, allocation-free.

The plant's articulated-body kernel (:mod:`.dynamics_kernel`) turns inertias
between frames with these: ``R A R^T`` for a general rotation, and for a turn
about z by its cosine and sine (the joint-aligned frames' common case).
"""

from __future__ import annotations

import numba
import numpy as np

from ..types import FloatArray


def axis_rotation(axis: FloatArray) -> FloatArray:
    """A rotation ``Q`` with ``Q e_z = axis`` (exact for the coordinate axes)."""
    flip = np.diag([1.0, -1.0, -1.0])  # a half turn about x: e_z -> -e_z
    if axis[2] < 0.0:
        return axis_rotation(-axis) @ flip
    k = np.cross([0.0, 0.0, 1.0], axis)  # the smallest rotation from e_z
    cross = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + cross + cross @ cross / (1.0 + axis[2])


@numba.njit(cache=True, inline="always")
def rotate_full(r, a):  # type: ignore[no-untyped-def]
    """``R A R^T`` of a 3 x 3 ``A`` (row-major ``a``), row-major out."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    a00, a01, a02, a10, a11, a12, a20, a21, a22 = a
    t00 = r00 * a00 + r01 * a10 + r02 * a20  # T = R A
    t01 = r00 * a01 + r01 * a11 + r02 * a21
    t02 = r00 * a02 + r01 * a12 + r02 * a22
    t10 = r10 * a00 + r11 * a10 + r12 * a20
    t11 = r10 * a01 + r11 * a11 + r12 * a21
    t12 = r10 * a02 + r11 * a12 + r12 * a22
    t20 = r20 * a00 + r21 * a10 + r22 * a20
    t21 = r20 * a01 + r21 * a11 + r22 * a21
    t22 = r20 * a02 + r21 * a12 + r22 * a22
    return (
        t00 * r00 + t01 * r01 + t02 * r02,
        t00 * r10 + t01 * r11 + t02 * r12,
        t00 * r20 + t01 * r21 + t02 * r22,
        t10 * r00 + t11 * r01 + t12 * r02,
        t10 * r10 + t11 * r11 + t12 * r12,
        t10 * r20 + t11 * r21 + t12 * r22,
        t20 * r00 + t21 * r01 + t22 * r02,
        t20 * r10 + t21 * r11 + t22 * r12,
        t20 * r20 + t21 * r21 + t22 * r22,
    )


@numba.njit(cache=True, inline="always")
def rotate_symmetric(r, a):  # type: ignore[no-untyped-def]
    """``R A R^T`` of a symmetric ``A`` (upper triangle ``a``), the same triangle out."""
    a00, a01, a02, a11, a12, a22 = a
    b = rotate_full(r, (a00, a01, a02, a01, a11, a12, a02, a12, a22))
    return b[0], b[1], b[2], b[4], b[5], b[8]


@numba.njit(cache=True, inline="always")
def turn_symmetric(c, s, a):  # type: ignore[no-untyped-def]
    """:func:`rotate_symmetric` for ``R = Rz`` of cosine ``c`` and sine ``s``."""
    a00, a01, a02, a11, a12, a22 = a
    t00, t01 = c * a00 - s * a01, c * a01 - s * a11  # T = Rz A: rows 0 and 1
    t10, t11 = s * a00 + c * a01, s * a01 + c * a11
    return (
        c * t00 - s * t01,
        s * t00 + c * t01,
        c * a02 - s * a12,
        s * t10 + c * t11,
        s * a02 + c * a12,
        a22,
    )


@numba.njit(cache=True, inline="always")
def turn_full(c, s, a):  # type: ignore[no-untyped-def]
    """:func:`rotate_full` for ``R = Rz`` of cosine ``c`` and sine ``s``."""
    a00, a01, a02, a10, a11, a12, a20, a21, a22 = a
    t00, t01, t02 = c * a00 - s * a10, c * a01 - s * a11, c * a02 - s * a12  # T = Rz A
    t10, t11, t12 = s * a00 + c * a10, s * a01 + c * a11, s * a02 + c * a12
    return (
        c * t00 - s * t01,
        s * t00 + c * t01,
        t02,
        c * t10 - s * t11,
        s * t10 + c * t11,
        t12,
        c * a20 - s * a21,
        s * a20 + c * a21,
        a22,
    )


__all__ = ["axis_rotation", "rotate_full", "rotate_symmetric", "turn_full", "turn_symmetric"]
