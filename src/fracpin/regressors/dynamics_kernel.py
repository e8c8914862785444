r"""Compiled (numba) forward dynamics of a plant: armature, friction, the articulated bodies.

Derivation and details: docs/theory.md (the documentation).
"""

from __future__ import annotations

import math

import numba
import numpy as np
import pinocchio as pin

from ..errors import ParameterError
from ..types import FloatArray
from .joint_terms import sign_of
from .momentum_kernel import (
    _AXIS,
    _IQ,
    _IV,
    _KIND,
    _PARENT,
    _POS,
    _ROT,
    _WIDTH,
    PRISMATIC,
    REVOLUTE,
    UNBOUNDED,
    describe,
)
from .rotation_kernel import axis_rotation, rotate_full, rotate_symmetric, turn_full, turn_symmetric

# columns of the table after momentum_kernel's: mass, first moment m c (3), rotational inertia
# about the body origin (6: xx xy xz yy yz zz), the placement in the parent's frame (rotation
# 3 x 3, translation 3), armature, viscous, coulomb, torque limit, all in the joint-aligned
# frames (the joint's axis along z); the last row: a0, 1/eps, flags
_MASS, _MC, _IO, _ROT_Z, _POS_Z = 19, 20, 23, 29, 38
_ARMATURE, _VISCOUS, _COULOMB, _LIMIT, _PLAIN = 41, 42, 43, 44, 45
TABLE_WIDTH = 46
_INV_EPS, _EXACT_SIGN, _FRICTION, _MANIFOLD = 6, 7, 8, 9
# work columns: the placement in the parent's frame (R, t), velocity, c, articulated inertia
# (21: the upper triangle, by blocks 11, 12, 22), bias force, U, D, u, acceleration
_R, _T, _VEL, _C, _IA, _PA, _U, _D, _UU, _A, _CS = 0, 9, 12, 18, 24, 45, 51, 57, 58, 59, 65
WORK_WIDTH = 67
_SIGNATURE = "void(f8[:, ::1], f8[:, ::1], f8[::1], f8[::1], f8[::1], f8[::1])"


def plant_table(
    model: pin.Model,
    armature: FloatArray,
    viscous: FloatArray,
    coulomb: FloatArray,
    smoothing: float,
    torque_limits: FloatArray | None = None,
) -> FloatArray:
    r"""The kernel's description of a model and its joints' armature and friction.

    Each body's quantities are expressed in its joint-aligned frame (the joint
    frame turned so that the axis is :math:`z`): the motion subspace is then
    a constant unit vector.

    Args:
        model: A fixed-base Pinocchio model (its inertias are the plant's).
        armature: Rotor inertia ``(nv,)`` [kg·m²].
        viscous: Viscous friction ``(nv,)`` [N·m·s/rad].
        coulomb: Coulomb friction ``(nv,)`` [N·m].
        smoothing: :math:`\varepsilon` [rad/s] of ``tanh(v/eps)`` (0: the exact sign).
        torque_limits: Saturation ``(nv,)`` [N·m or N], ``None`` for none.

    Returns:
        Array ``(nbodies + 1, TABLE_WIDTH)``.

    Raises:
        ParameterError: A joint that is not a revolute, continuous or prismatic
            joint about a fixed axis (named).
    """
    static = describe(model)
    if static is None:
        raise _unsupported(model)
    nb = model.njoints - 1
    table = np.zeros((nb + 1, TABLE_WIDTH))
    table[:, :_WIDTH] = static
    aligned = [axis_rotation(static[i, _AXIS : _AXIS + 3]) for i in range(nb)]
    for i in range(nb):
        row, inertia, iv = table[i], model.inertias[i + 1], int(static[i, _IV])
        parent = int(static[i, _PARENT])
        q_i, q_parent = aligned[i], (np.eye(3) if parent < 0 else aligned[parent])
        mass, com = inertia.mass, q_i.T @ inertia.lever
        about_com = q_i.T @ np.asarray(inertia.inertia) @ q_i
        about_origin = about_com + mass * (com @ com * np.eye(3) - np.outer(com, com))
        row[_MASS] = mass
        row[_MC : _MC + 3] = mass * com
        row[_IO : _IO + 6] = about_origin[np.triu_indices(3)]
        rotation = static[i, _ROT : _ROT + 9].reshape(3, 3)
        row[_ROT_Z : _ROT_Z + 9] = (q_parent.T @ rotation @ q_i).reshape(9)
        row[_POS_Z : _POS_Z + 3] = q_parent.T @ static[i, _POS : _POS + 3]
        plain = np.array_equal(row[_ROT_Z : _ROT_Z + 9], np.eye(3).reshape(9))
        row[_PLAIN] = float(plain and static[i, _KIND] != PRISMATIC)  # X = (Rz(q), t)
        row[[_ARMATURE, _VISCOUS, _COULOMB]] = armature[iv], viscous[iv], coulomb[iv]
        row[_LIMIT] = np.inf if torque_limits is None else torque_limits[iv]
    last = table[nb]
    last[_INV_EPS] = 1.0 / smoothing if smoothing > 0.0 else 0.0
    last[_EXACT_SIGN] = float(smoothing == 0.0)
    last[_FRICTION] = float(bool(np.any(viscous) or np.any(coulomb)))
    last[_MANIFOLD] = float(bool(np.any(static[:nb, _KIND] == UNBOUNDED)))
    return table


def _unsupported(model: pin.Model) -> ParameterError:
    """The error naming the first joint the compiled engine cannot simulate."""
    for i in range(1, model.njoints):
        joint, name = model.joints[i], model.names[i]
        if describe(_single(joint)) is None:
            return ParameterError(
                f"the compiled plant engine does not support joint {name!r} ({joint.shortname()}):"
                ' only revolute, continuous and prismatic joints; use engine="pinocchio"',
                name="engine", value=name, expected="revolute, continuous or prismatic joints",
            )  # fmt: skip
    return ParameterError("the compiled plant engine does not support this model", name="engine")


def _single(joint: pin.JointModel) -> pin.Model:
    model = pin.Model()
    model.addJoint(0, joint, pin.SE3.Identity(), "joint")
    return model


def work_array(table: FloatArray) -> FloatArray:
    """Scratch memory of :func:`forward_dynamics` for the model of ``table``."""
    return np.zeros((table.shape[0], WORK_WIDTH))


@numba.njit(cache=True, inline="always")
def _motion_to_child(work, i, x0, x1, x2, x3, x4, x5):  # type: ignore[no-untyped-def]
    """``X_i x``: a motion of the parent's frame in body ``i``'s (``R^T (l + w x t), R^T w``)."""
    t0, t1, t2 = work[i, _T], work[i, _T + 1], work[i, _T + 2]
    l0 = x0 + x4 * t2 - x5 * t1
    l1 = x1 + x5 * t0 - x3 * t2
    l2 = x2 + x3 * t1 - x4 * t0
    r00, r01, r02 = work[i, _R], work[i, _R + 1], work[i, _R + 2]
    r10, r11, r12 = work[i, _R + 3], work[i, _R + 4], work[i, _R + 5]
    r20, r21, r22 = work[i, _R + 6], work[i, _R + 7], work[i, _R + 8]
    return (
        r00 * l0 + r10 * l1 + r20 * l2,
        r01 * l0 + r11 * l1 + r21 * l2,
        r02 * l0 + r12 * l1 + r22 * l2,
        r00 * x3 + r10 * x4 + r20 * x5,
        r01 * x3 + r11 * x4 + r21 * x5,
        r02 * x3 + r12 * x4 + r22 * x5,
    )


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _aba(table, q, v, tau, work, out):  # type: ignore[no-untyped-def]
    """``out = (M + I_a)^{-1}(tau - friction - C v - g)``: the ABA in joint-aligned body frames.

    A revolute joint's motion subspace is ``e_5`` (the angular z), a prismatic one's ``e_2``.
    """
    nb = table.shape[0] - 1
    for i in range(nb):  # placements, velocities, c, inertias and bias forces, base to tip
        prismatic = table[i, _KIND] == PRISMATIC
        iq = int(table[i, _IQ])
        qd = v[int(table[i, _IV])]
        e00, e01, e02 = table[i, _ROT_Z], table[i, _ROT_Z + 1], table[i, _ROT_Z + 2]
        e10, e11, e12 = table[i, _ROT_Z + 3], table[i, _ROT_Z + 4], table[i, _ROT_Z + 5]
        e20, e21, e22 = table[i, _ROT_Z + 6], table[i, _ROT_Z + 7], table[i, _ROT_Z + 8]
        t0, t1, t2 = table[i, _POS_Z], table[i, _POS_Z + 1], table[i, _POS_Z + 2]
        if prismatic:  # X = (E, t + d E e_z)
            d = q[iq]
            t0, t1, t2 = t0 + d * e02, t1 + d * e12, t2 + d * e22
        else:  # X = (E Rz(q), t)
            if table[i, _KIND] == REVOLUTE:
                c, sn = math.cos(q[iq]), math.sin(q[iq])
            else:
                c, sn = q[iq], q[iq + 1]
            work[i, _CS], work[i, _CS + 1] = c, sn
            e00, e01 = c * e00 + sn * e01, c * e01 - sn * e00
            e10, e11 = c * e10 + sn * e11, c * e11 - sn * e10
            e20, e21 = c * e20 + sn * e21, c * e21 - sn * e20
        work[i, _R], work[i, _R + 1], work[i, _R + 2] = e00, e01, e02
        work[i, _R + 3], work[i, _R + 4], work[i, _R + 5] = e10, e11, e12
        work[i, _R + 6], work[i, _R + 7], work[i, _R + 8] = e20, e21, e22
        work[i, _T], work[i, _T + 1], work[i, _T + 2] = t0, t1, t2
        parent = int(table[i, _PARENT])
        if parent < 0:
            l0 = l1 = l2 = w0 = w1 = w2 = 0.0
        else:
            l0, l1, l2, w0, w1, w2 = _motion_to_child(
                work, i, work[parent, _VEL], work[parent, _VEL + 1], work[parent, _VEL + 2],
                work[parent, _VEL + 3], work[parent, _VEL + 4], work[parent, _VEL + 5],
            )  # fmt: skip
        if prismatic:  # c = V x S qd, S = e_2 (the linear z) or e_5 (the angular z)
            l2 += qd
            c0, c1, c3, c4 = w1 * qd, -w0 * qd, 0.0, 0.0
        else:
            w2 += qd
            c0, c1, c3, c4 = l1 * qd, -l0 * qd, w1 * qd, -w0 * qd
        work[i, _VEL], work[i, _VEL + 1], work[i, _VEL + 2] = l0, l1, l2
        work[i, _VEL + 3], work[i, _VEL + 4], work[i, _VEL + 5] = w0, w1, w2
        work[i, _C], work[i, _C + 1], work[i, _C + 2] = c0, c1, 0.0
        work[i, _C + 3], work[i, _C + 4], work[i, _C + 5] = c3, c4, 0.0
        m = table[i, _MASS]
        h0, h1, h2 = table[i, _MC], table[i, _MC + 1], table[i, _MC + 2]
        j00, j01, j02 = table[i, _IO], table[i, _IO + 1], table[i, _IO + 2]
        j11, j12, j22 = table[i, _IO + 3], table[i, _IO + 4], table[i, _IO + 5]
        ia = _IA  # the body's inertia: m 1, -m [c]x above, I_o
        work[i, ia], work[i, ia + 1], work[i, ia + 2] = m, 0.0, 0.0
        work[i, ia + 3], work[i, ia + 4], work[i, ia + 5] = m, 0.0, m
        work[i, ia + 6], work[i, ia + 7], work[i, ia + 8] = 0.0, h2, -h1
        work[i, ia + 9], work[i, ia + 10], work[i, ia + 11] = -h2, 0.0, h0
        work[i, ia + 12], work[i, ia + 13], work[i, ia + 14] = h1, -h0, 0.0
        work[i, ia + 15], work[i, ia + 16], work[i, ia + 17] = j00, j01, j02
        work[i, ia + 18], work[i, ia + 19], work[i, ia + 20] = j11, j12, j22
        f0 = m * l0 + (w1 * h2 - w2 * h1)  # momentum: m l + w x (m c), (m c) x l + I_o w
        f1 = m * l1 + (w2 * h0 - w0 * h2)
        f2 = m * l2 + (w0 * h1 - w1 * h0)
        n0 = (h1 * l2 - h2 * l1) + (j00 * w0 + j01 * w1 + j02 * w2)
        n1 = (h2 * l0 - h0 * l2) + (j01 * w0 + j11 * w1 + j12 * w2)
        n2 = (h0 * l1 - h1 * l0) + (j02 * w0 + j12 * w1 + j22 * w2)
        work[i, _PA] = w1 * f2 - w2 * f1  # V x* (f, n)
        work[i, _PA + 1] = w2 * f0 - w0 * f2
        work[i, _PA + 2] = w0 * f1 - w1 * f0
        work[i, _PA + 3] = (w1 * n2 - w2 * n1) + (l1 * f2 - l2 * f1)
        work[i, _PA + 4] = (w2 * n0 - w0 * n2) + (l2 * f0 - l0 * f2)
        work[i, _PA + 5] = (w0 * n1 - w1 * n0) + (l0 * f1 - l1 * f0)
    for i in range(nb - 1, -1, -1):  # U, D, u; articulated inertias and bias forces to parents
        ia = _IA
        a00, a01, a02 = work[i, ia], work[i, ia + 1], work[i, ia + 2]
        a11, a12, a22 = work[i, ia + 3], work[i, ia + 4], work[i, ia + 5]
        b00, b01, b02 = work[i, ia + 6], work[i, ia + 7], work[i, ia + 8]
        b10, b11, b12 = work[i, ia + 9], work[i, ia + 10], work[i, ia + 11]
        b20, b21, b22 = work[i, ia + 12], work[i, ia + 13], work[i, ia + 14]
        d00, d01, d02 = work[i, ia + 15], work[i, ia + 16], work[i, ia + 17]
        d11, d12, d22 = work[i, ia + 18], work[i, ia + 19], work[i, ia + 20]
        iv = int(table[i, _IV])
        if table[i, _KIND] == PRISMATIC:  # U = I^A S: the column of the joint's axis
            u0, u1, u2, u3, u4, u5 = a02, a12, a22, b20, b21, b22
            bias = work[i, _PA + 2]
        else:
            u0, u1, u2, u3, u4, u5 = b02, b12, b22, d02, d12, d22
            bias = work[i, _PA + 5]
        d = table[i, _ARMATURE] + (u2 if table[i, _KIND] == PRISMATIC else u5)
        u = tau[iv]
        if table[nb, _FRICTION] != 0.0:
            qd = v[iv]
            sgn = sign_of(qd, table[nb, _INV_EPS], table[nb, _EXACT_SIGN] != 0.0)
            u = u - ((table[i, _VISCOUS] * qd + table[i, _COULOMB] * sgn) + 0.0)
        u -= bias
        work[i, _U], work[i, _U + 1], work[i, _U + 2] = u0, u1, u2
        work[i, _U + 3], work[i, _U + 4], work[i, _U + 5] = u3, u4, u5
        work[i, _D], work[i, _UU] = d, u
        parent = int(table[i, _PARENT])
        if parent < 0:
            continue
        inv_d = 1.0 / d  # I^a = I^A - U U^T / D, p^a = p^A + I^a c + U u / D
        g0, g1, g2 = u0 * inv_d, u1 * inv_d, u2 * inv_d
        g3, g4, g5 = u3 * inv_d, u4 * inv_d, u5 * inv_d
        a00, a01, a02, a11, a12, a22 = (
            a00 - g0 * u0, a01 - g0 * u1, a02 - g0 * u2, a11 - g1 * u1, a12 - g1 * u2, a22 - g2 * u2
        )  # fmt: skip
        b00, b01, b02 = b00 - g0 * u3, b01 - g0 * u4, b02 - g0 * u5
        b10, b11, b12 = b10 - g1 * u3, b11 - g1 * u4, b12 - g1 * u5
        b20, b21, b22 = b20 - g2 * u3, b21 - g2 * u4, b22 - g2 * u5
        d00, d01, d02 = d00 - g3 * u3, d01 - g3 * u4, d02 - g3 * u5
        d11, d12, d22 = d11 - g4 * u4, d12 - g4 * u5, d22 - g5 * u5
        c0, c1, c3, c4 = work[i, _C], work[i, _C + 1], work[i, _C + 3], work[i, _C + 4]
        ud = u * inv_d
        f0 = work[i, _PA] + (a00 * c0 + a01 * c1 + b00 * c3 + b01 * c4) + u0 * ud
        f1 = work[i, _PA + 1] + (a01 * c0 + a11 * c1 + b10 * c3 + b11 * c4) + u1 * ud
        f2 = work[i, _PA + 2] + (a02 * c0 + a12 * c1 + b20 * c3 + b21 * c4) + u2 * ud
        n0 = work[i, _PA + 3] + (b00 * c0 + b10 * c1 + d00 * c3 + d01 * c4) + u3 * ud
        n1 = work[i, _PA + 4] + (b01 * c0 + b11 * c1 + d01 * c3 + d11 * c4) + u4 * ud
        n2 = work[i, _PA + 5] + (b02 * c0 + b12 * c1 + d02 * c3 + d12 * c4) + u5 * ud
        # to the parent's frame: rotate by R, then move the origin by t (P = [t]x):
        # 11 = R A11 R^T, 12 = R A12 R^T - 11 P, 22 = R A22 R^T + Z + Z^T + P 11 P with Z = P 12
        r = (work[i, _R], work[i, _R + 1], work[i, _R + 2], work[i, _R + 3], work[i, _R + 4],
             work[i, _R + 5], work[i, _R + 6], work[i, _R + 7], work[i, _R + 8])  # fmt: skip
        t0, t1, t2 = work[i, _T], work[i, _T + 1], work[i, _T + 2]
        if table[i, _PLAIN] != 0.0:  # R = Rz(q)
            c, sn = work[i, _CS], work[i, _CS + 1]
            a00, a01, a02, a11, a12, a22 = turn_symmetric(c, sn, (a00, a01, a02, a11, a12, a22))
            b00, b01, b02, b10, b11, b12, b20, b21, b22 = turn_full(
                c, sn, (b00, b01, b02, b10, b11, b12, b20, b21, b22)
            )
            d00, d01, d02, d11, d12, d22 = turn_symmetric(c, sn, (d00, d01, d02, d11, d12, d22))
        else:
            a00, a01, a02, a11, a12, a22 = rotate_symmetric(r, (a00, a01, a02, a11, a12, a22))
            b00, b01, b02, b10, b11, b12, b20, b21, b22 = rotate_full(
                r, (b00, b01, b02, b10, b11, b12, b20, b21, b22)
            )
            d00, d01, d02, d11, d12, d22 = rotate_symmetric(r, (d00, d01, d02, d11, d12, d22))
        w00, w01, w02 = a01 * t2 - a02 * t1, a02 * t0 - a00 * t2, a00 * t1 - a01 * t0  # W = 11 P
        w10, w11, w12 = a11 * t2 - a12 * t1, a12 * t0 - a01 * t2, a01 * t1 - a11 * t0
        w20, w21, w22 = a12 * t2 - a22 * t1, a22 * t0 - a02 * t2, a02 * t1 - a12 * t0
        b00, b01, b02 = b00 - w00, b01 - w01, b02 - w02
        b10, b11, b12 = b10 - w10, b11 - w11, b12 - w12
        b20, b21, b22 = b20 - w20, b21 - w21, b22 - w22
        z00, z01, z02 = t1 * b20 - t2 * b10, t1 * b21 - t2 * b11, t1 * b22 - t2 * b12  # Z = P 12
        z10, z11, z12 = t2 * b00 - t0 * b20, t2 * b01 - t0 * b21, t2 * b02 - t0 * b22
        z20, z21, z22 = t0 * b10 - t1 * b00, t0 * b11 - t1 * b01, t0 * b12 - t1 * b02
        d00 += (z00 + z00) + (t1 * w20 - t2 * w10)  # + P W
        d01 += (z01 + z10) + (t1 * w21 - t2 * w11)
        d02 += (z02 + z20) + (t1 * w22 - t2 * w12)
        d11 += (z11 + z11) + (t2 * w01 - t0 * w21)
        d12 += (z12 + z21) + (t2 * w02 - t0 * w22)
        d22 += (z22 + z22) + (t0 * w12 - t1 * w02)
        ia = _IA
        work[parent, ia] += a00
        work[parent, ia + 1] += a01
        work[parent, ia + 2] += a02
        work[parent, ia + 3] += a11
        work[parent, ia + 4] += a12
        work[parent, ia + 5] += a22
        work[parent, ia + 6] += b00
        work[parent, ia + 7] += b01
        work[parent, ia + 8] += b02
        work[parent, ia + 9] += b10
        work[parent, ia + 10] += b11
        work[parent, ia + 11] += b12
        work[parent, ia + 12] += b20
        work[parent, ia + 13] += b21
        work[parent, ia + 14] += b22
        work[parent, ia + 15] += d00
        work[parent, ia + 16] += d01
        work[parent, ia + 17] += d02
        work[parent, ia + 18] += d11
        work[parent, ia + 19] += d12
        work[parent, ia + 20] += d22
        r00, r01, r02, r10, r11, r12, r20, r21, r22 = r  # force: R f, R n + t x R f
        g0 = r00 * f0 + r01 * f1 + r02 * f2
        g1 = r10 * f0 + r11 * f1 + r12 * f2
        g2 = r20 * f0 + r21 * f1 + r22 * f2
        work[parent, _PA] += g0
        work[parent, _PA + 1] += g1
        work[parent, _PA + 2] += g2
        work[parent, _PA + 3] += (r00 * n0 + r01 * n1 + r02 * n2) + (t1 * g2 - t2 * g1)
        work[parent, _PA + 4] += (r10 * n0 + r11 * n1 + r12 * n2) + (t2 * g0 - t0 * g2)
        work[parent, _PA + 5] += (r20 * n0 + r21 * n1 + r22 * n2) + (t0 * g1 - t1 * g0)
    for i in range(nb):  # accelerations, base to tip
        parent = int(table[i, _PARENT])
        if parent < 0:
            x = (table[nb, 0], table[nb, 1], table[nb, 2], table[nb, 3], table[nb, 4],
                 table[nb, 5])  # fmt: skip
        else:
            x = (work[parent, _A], work[parent, _A + 1], work[parent, _A + 2],
                 work[parent, _A + 3], work[parent, _A + 4], work[parent, _A + 5])  # fmt: skip
        a0, a1, a2, a3, a4, a5 = _motion_to_child(work, i, x[0], x[1], x[2], x[3], x[4], x[5])
        a0 += work[i, _C]
        a1 += work[i, _C + 1]
        a3 += work[i, _C + 3]
        a4 += work[i, _C + 4]
        u0, u1, u2 = work[i, _U], work[i, _U + 1], work[i, _U + 2]
        u3, u4, u5 = work[i, _U + 3], work[i, _U + 4], work[i, _U + 5]
        qdd = work[i, _UU] - (u0 * a0 + u1 * a1 + u2 * a2 + u3 * a3 + u4 * a4 + u5 * a5)
        qdd = qdd / work[i, _D]
        if table[i, _KIND] == PRISMATIC:
            a2 += qdd
        else:
            a5 += qdd
        work[i, _A], work[i, _A + 1], work[i, _A + 2] = a0, a1, a2
        work[i, _A + 3], work[i, _A + 4], work[i, _A + 5] = a3, a4, a5
        out[int(table[i, _IV])] = qdd


@numba.njit(_SIGNATURE, cache=True, nogil=True, error_model="numpy")
def forward_dynamics(
    table: FloatArray, work: FloatArray, q: FloatArray, v: FloatArray, tau: FloatArray,
    out: FloatArray,
) -> None:  # fmt: skip
    """``out`` = the joint acceleration [rad/s² or m/s²] at ``(q, v)`` under ``tau`` [N·m or N].

    Args:
        table: :func:`plant_table` of the model.
        work: :func:`work_array` of the table.
        q: Configuration ``(nq,)`` (not checked).
        v: Velocity ``(nv,)`` (not checked).
        tau: Joint torque ``(nv,)``, before friction.
        out: Written ``(nv,)``.
    """
    _aba(table, q, v, tau, work, out)


@numba.njit(cache=True, nogil=True, inline="always")
def integrate_configuration(table, q, dq, out):  # type: ignore[no-untyped-def]
    """``out = q ⊕ dq``: addition, (cos, sin) rotated for continuous joints (as Pinocchio)."""
    nb = table.shape[0] - 1
    if table[nb, _MANIFOLD] == 0.0:
        for k in range(q.size):
            out[k] = q[k] + dq[k]
        return
    for i in range(nb):
        iq, iv = int(table[i, _IQ]), int(table[i, _IV])
        if table[i, _KIND] == UNBOUNDED:
            ca, sa, co, so = q[iq], q[iq + 1], math.cos(dq[iv]), math.sin(dq[iv])
            x, y = ca * co - sa * so, sa * co + ca * so
            scale = (3.0 - (x * x + y * y)) / 2.0
            out[iq], out[iq + 1] = x * scale, y * scale
        else:
            out[iq] = q[iq] + dq[iv]


__all__ = [
    "TABLE_WIDTH",
    "WORK_WIDTH",
    "forward_dynamics",
    "integrate_configuration",
    "plant_table",
    "work_array",
]
