r"""The compiled loop of :mod:`~fracpin.simulation.compiled_run`: steps, diagnostics, plant.

:func:`run_steps` runs steps of a closed loop made of fracpin's own compiled
parts — the sliding surface, the Slotine–Li regressor, the filters, the order
selector's sampling, the adaptation step and the torque of the composite
controller, its diagnostics, the saturation and the compiled plant's RK4
steps — on the arrays of the ordinary loop's objects, and records the rows,
until a step that needs Python. The kernels are the ordinary loop's; the
sums of the projections (:math:`Y^Ts`, :math:`Y_{std} E`, the order
selector's :math:`W^TW`, :math:`W\hat\theta - y` and ``V``) run in index
order where numpy may group them otherwise.
"""

from __future__ import annotations

import numba
import numpy as np

from ..controllers.fused_step import DONE, NOT_SPD, adapt_step, filter_step
from ..controllers.tracking import feedback_torque, surface_kernel
from ..fractional.engine import TINY
from ..fractional.modal_kernel import flush_tiny
from ..regressors.momentum_kernel import momentum_beta_kernel
from ..regressors.slotine_li_kernel import slotine_li_kernel
from ..types import FloatArray
from .rk4_kernel import rk4_steps

#: :func:`run_steps`'s stops besides reaching its last step.
STAGED, NOT_FINITE, DIVERGED = 1, 2, 3


@numba.njit(cache=True, nogil=True)
def _project(Y_std: FloatArray, columns: np.ndarray, projection: FloatArray, Y: FloatArray) -> None:
    """``Y = Y_std[:, columns]`` (empty ``columns``: ``Y_std @ projection``, in index order)."""
    nv, dim = Y.shape
    if columns.size:
        for i in range(nv):
            for a in range(dim):
                Y[i, a] = Y_std[i, columns[a]]
        return
    for i in range(nv):
        for a in range(dim):
            total = 0.0
            for c in range(projection.shape[0]):
                total += Y_std[i, c] * projection[c, a]
            Y[i, a] = total


@numba.njit(cache=True, nogil=True)
def _fallback(
    P_inv: FloatArray, midpoint: FloatArray, nv: int, dim: int, theta: FloatArray, dt: float,
    theta_next: FloatArray,
) -> None:  # fmt: skip
    """The least-squares step where the compiled Cholesky failed: a least-squares solve.

    On the period's averages (``midpoint[1]``), as
    :meth:`~fracpin.controllers.gain.AdaptationGain.midpoint_fallback` (which
    tries LAPACK's Cholesky first); ``P_inv`` becomes the new information
    matrix; NaN when the data are not finite (the loop diverged).
    """
    middle = midpoint[1]
    W = np.ascontiguousarray(middle[:nv, :dim])
    y, Yts = middle[nv, :nv].copy(), middle[nv + 1, :dim].copy()
    lhs = dt * (W.T @ W) + P_inv
    grad = Yts + W.T @ (W @ theta - y)
    if np.all(np.isfinite(lhs)) and np.all(np.isfinite(grad)):
        step = np.linalg.lstsq(lhs, grad)[0]
    else:
        step = np.full(dim, np.nan)
    P_inv[:, :] = lhs
    theta_next[:] = theta - dt * step


@numba.njit(cache=True, nogil=True)
def _record_controller(
    k: int, index: int, rows: FloatArray, output: FloatArray, nv: int, dim: int,
    theta: FloatArray, theta_true: FloatArray, P_inv: FloatArray, pe: FloatArray,
    alpha: float, static: FloatArray, q: FloatArray, pair: FloatArray, kinematics: FloatArray,
    columns: np.ndarray, projection: FloatArray, Y: FloatArray, known_armature: FloatArray,
    s_col: FloatArray, e_i_col: FloatArray, pe_col: FloatArray, alpha_col: FloatArray,
    index_col: FloatArray, error_col: FloatArray, V_col: FloatArray,
) -> None:  # fmt: skip
    """Row ``k`` of the diagnostics the composite controller records (empty columns: skipped).

    ``Y`` is overwritten (with the momentum regressor at ``s``, for ``V``).
    """
    s = rows[2]
    if s_col.size:
        s_col[k] = s
    if e_i_col.size:
        bank = output.reshape(output.shape[0], nv, dim + 1)
        for i in range(nv):
            total = 0.0
            for a in range(dim):
                total += bank[index, i, a] * theta[a]
            e_i_col[k, i] = total - bank[index, i, dim]
    if pe_col.size:
        pe_col[k] = pe
    if alpha_col.size:
        alpha_col[k] = alpha
    if index_col.size:
        index_col[k] = index
    if theta_true.size == 0:
        return
    error = theta - theta_true
    if error_col.size:
        error_col[k] = error
    if V_col.size:
        momentum_beta_kernel(static, q, s, pair, kinematics)
        _project(pair[0], columns, projection, Y)
        kinetic = s @ (Y @ theta_true)
        if known_armature.size:
            kinetic += s @ (known_armature * s)
        V_col[k] = 0.5 * kinetic + 0.5 * ((error @ P_inv) @ error)


@numba.njit(cache=True, nogil=True)
def _sample(
    output: FloatArray, nv: int, dim: int, theta: FloatArray, Q: FloatArray,
    residual: FloatArray, decay: float, weight: float, noise: bool,
) -> None:  # fmt: skip
    r"""The order selector's sample: :math:`Q_j \leftarrow \mu Q_j + w W_j^T W_j`, residuals too.

    :meth:`~fracpin.controllers.order_selection.OrderSelector.update`'s
    accumulation (with ``noise``, the a-priori residuals
    :math:`r_j = W_j\hat\theta - y_j`), sums in index order.
    """
    n = output.shape[0]
    bank = output.reshape(n, nv, dim + 1)
    for j in range(n):
        Qj = Q[j]
        for a in range(dim):
            for b in range(dim):
                total = 0.0
                for i in range(nv):
                    total += bank[j, i, a] * bank[j, i, b]
                Qj[a, b] = Qj[a, b] * decay + weight * total
        accumulated = residual[j] * decay
        if noise:
            squares = 0.0
            for i in range(nv):
                predicted = 0.0
                for a in range(dim):
                    predicted += bank[j, i, a] * theta[a]
                error = predicted - bank[j, i, dim]
                squares += error * error
            accumulated += weight * squares
        residual[j] = accumulated


@numba.njit(cache=True, nogil=True)
def run_steps(
    k0: int, k_end: int, counters: np.ndarray,
    q_d_rows: FloatArray, v_d_rows: FloatArray, a_d_rows: FloatArray, row0: int,
    lam: FloatArray, rows: FloatArray, sl_std: FloatArray, sl_work: FloatArray,
    Y: FloatArray, Yts: FloatArray, held_torque: FloatArray, theta: FloatArray,
    theta_next: FloatArray, residual: FloatArray, work: FloatArray,
    theta_true: FloatArray, pe: FloatArray, alpha: float, Q: FloatArray,
    excitation_residual: FloatArray, decay: float, weight: float, noise: bool,
    limits: FloatArray, table: FloatArray, plant_work: FloatArray, stages: FloatArray,
    q: FloatArray, v: FloatArray, h: float, substeps: int, speed2: float,
    q_rec: FloatArray, v_rec: FloatArray, q_d_rec: FloatArray, v_d_rec: FloatArray,
    tau_rec: FloatArray, theta_rec: FloatArray, tau_cmd: FloatArray, s_col: FloatArray,
    e_i_col: FloatArray, pe_col: FloatArray, alpha_col: FloatArray, index_col: FloatArray,
    error_col: FloatArray, V_col: FloatArray,
    static: FloatArray, pair: FloatArray, kinematics: FloatArray, columns: np.ndarray,
    projection: FloatArray, inv_dt: float, last: FloatArray, u: FloatArray,
    armature: FloatArray, previous_v: FloatArray, poles: FloatArray, weights: FloatArray,
    modes: FloatArray, held: FloatArray, foh: bool, output: FloatArray, prefilter: FloatArray,
    prefilter_state: FloatArray, prefilter_inputs: FloatArray,
    least_squares: bool, P_inv: FloatArray, P_next: FloatArray, gamma: FloatArray,
    diagonal: bool, dt: float, midpoint: FloatArray, KD: FloatArray, known_armature: FloatArray,
) -> tuple[int, int]:  # fmt: skip
    """Run steps ``k0, k0 + 1, ...`` up to ``k_end`` (excluded) while nothing needs Python.

    ``counters`` holds ``[count, stride, refresh, index, phase, period]`` of the
    order selector and the filter bank's engine (count and phase advanced);
    ``Q``, ``excitation_residual``, ``decay``, ``weight`` and ``noise`` the
    selector's information matrices and residuals (accumulated on its
    sampling steps, :func:`_sample`), its forgetting factor and sample weight,
    and whether it weighs the residuals;
    ``theta`` the estimate (updated), ``held_torque`` the torque applied over
    the last period (updated), ``q`` and ``v`` the plant's state (updated).
    The arguments after ``V_col`` are
    :meth:`~fracpin.controllers.fused_step.FusedStep.filter_arrays` and
    :meth:`~fracpin.controllers.fused_step.FusedStep.gain_arrays` (the
    controller's objects' arrays; the Slotine–Li regressor is projected with the
    filtered regressor's ``columns`` or ``projection``, the same parametrization);
    the columns of the recorder are empty where not recorded.

    Returns:
        ``(k, stop)``: the first step not done, and why — ``0`` (``k_end``
        reached), :data:`STAGED` (step ``k`` needs Python: untouched),
        :data:`NOT_FINITE` (the torque or the estimate of step ``k`` is not
        finite: its filters and estimate advanced, nothing recorded),
        :data:`DIVERGED` (the plant's state after step ``k - 1`` ran away; its
        row is recorded).
    """
    nv, dim = Y.shape
    count, stride, refresh, index = counters[0], counters[1], counters[2], counters[3]
    phase, period = counters[4], counters[5]
    tau = np.empty(nv)
    k = k0
    stop = 0
    while k < k_end:
        if count % refresh == 0:  # the selector's eigenvalues and choice: Python's
            stop = STAGED
            break
        row = k - row0
        q_d, v_d, a_d = q_d_rows[row], v_d_rows[row], a_d_rows[row]
        if surface_kernel(q, v, q_d, v_d, a_d, lam, rows) != 0:
            stop = STAGED
            break
        s, v_r, a_r = rows[2], rows[3], rows[4]
        slotine_li_kernel(static, q, v, v_r, a_r, sl_std, sl_work)
        _project(sl_std, columns, projection, Y)
        for a in range(dim):
            total = 0.0
            for i in range(nv):
                total += Y[i, a] * s[i]
            Yts[a] = total
        filter_step(
            q, v, held_torque, static, pair, kinematics, columns, projection, inv_dt, last, u,
            armature, previous_v, poles, weights, modes, held, foh, output, prefilter,
            prefilter_state, prefilter_inputs,
        )  # fmt: skip
        if count % stride == 0:
            _sample(output, nv, dim, theta, Q, excitation_residual, decay, weight, noise)
        status = adapt_step(
            index, theta, Yts, Y, s, a_r, theta_next, residual, work, tau, output,
            least_squares, P_inv, P_next, gamma, diagonal, dt, midpoint, KD, known_armature,
        )  # fmt: skip
        count += 1
        phase += 1
        if phase == period:
            phase = 0
            flush_tiny(modes, TINY)
        if status == NOT_SPD:
            _fallback(P_inv, midpoint, nv, dim, theta, dt, theta_next)
            P_next[:, :] = P_inv
            finite = feedback_torque(Y, theta_next, KD, s, a_r, known_armature, tau)
            status = DONE if finite else NOT_FINITE
        if status != DONE:
            stop = NOT_FINITE
            break
        if least_squares:
            P_inv[:, :] = P_next
        theta[:] = theta_next
        _record_controller(
            k, index, rows, output, nv, dim, theta, theta_true, P_inv, pe, alpha, static, q,
            pair, kinematics, columns, projection, Y, known_armature, s_col, e_i_col, pe_col,
            alpha_col, index_col, error_col, V_col,
        )  # fmt: skip
        if tau_cmd.size:
            tau_cmd[k] = tau
        if limits.size:
            for i in range(nv):
                tau[i] = min(max(tau[i], -limits[i]), limits[i])
        q_rec[k] = q
        v_rec[k] = v
        q_d_rec[k] = q_d
        v_d_rec[k] = v_d
        theta_rec[k] = theta
        rk4_steps(table, plant_work, stages, q, v, tau, h, substeps)
        applied = stages[1, :nv]
        tau_rec[k] = applied
        held_torque[:] = applied
        k += 1
        if not (v @ v < speed2 and np.isfinite(q @ q)):
            stop = DIVERGED
            break
    counters[0], counters[4] = count, phase
    return k, stop


__all__ = ["DIVERGED", "NOT_FINITE", "STAGED", "run_steps"]
