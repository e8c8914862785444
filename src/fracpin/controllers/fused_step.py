r"""The composite update's steady state in one compiled call.

A step of :class:`~fracpin.controllers.composite.CompositeAdaptiveController`
runs, after the sliding surface and the Slotine–Li regressor, seven compiled
kernels from four objects: the momentum and :math:`\beta` regressors, the
filter input, the modal filter bank, the prefilter, the midpoint adaptation
step and the torque. From Python each costs its call (~1 µs on these
machines, whatever it computes) and the objects' bookkeeping around it
costs as much again. :func:`composite_step` calls the same kernels, in the
same order, on the same arrays, from one compiled call, so its results are
bit for bit those of the staged path (tests).

It covers the steps where nothing but arithmetic happens: filters and
adaptation started, the order selector neither sampling nor refreshing
(nine steps in ten with the default 2 ms sampling), no delay, the
compiled description of every joint, no Coulomb or other per-joint
columns, the identity weight without forgetting. Every other step takes
the staged path, which stays the reference: :class:`FusedStep` only
decides, gathers the arrays and does the objects' bookkeeping.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np

from ..fractional.modal_kernel import modal_step
from ..fractional.prefilter import cascade_step
from ..regressors.momentum_kernel import (
    filter_input_columns,
    filter_input_matrix,
    momentum_beta_kernel,
)
from ..types import FloatArray
from .constant_kernel import midpoint_constant_step
from .gain_kernel import midpoint_least_squares_step
from .tracking import TrackingState, feedback_torque

#: :func:`composite_step`'s results.
DONE, NOT_SPD, NOT_FINITE = 0, 1, 2

_SIGNATURE = (
    "i8(f8[:], f8[:], f8[:], i8, f8[:], f8[:], f8[:, :], f8[:], f8[:], f8[::1], f8[::1],"
    " f8[:, ::1], f8[::1],"  # this step's
    " f8[:, ::1], f8[:, :, :], f8[:, ::1], i8[::1], f8[:, ::1], f8, f8[:, ::1], f8[:, ::1],"
    " f8[::1], f8[::1], f8[::1], f8[:, ::1], f8[:, ::1], f8[::1], b1, f8[:, ::1], f8[::1],"
    " f8[:, ::1], f8[:, ::1],"  # FusedStep.filter_arrays()
    " b1, f8[:, ::1], f8[:, ::1], f8[:, ::1], b1, f8, f8[:, :, ::1], f8[:, ::1], f8[::1])"
)  # FusedStep.gain_arrays()


@numba.njit(cache=True, nogil=True)
def filter_step(
    q: FloatArray, v: FloatArray, tau_held: FloatArray,
    static: FloatArray, pair: FloatArray, kinematics: FloatArray, columns: np.ndarray,
    projection: FloatArray, inv_dt: float, last: FloatArray, u: FloatArray,
    armature: FloatArray, previous_v: FloatArray, poles: FloatArray, weights: FloatArray,
    modes: FloatArray, held: FloatArray, foh: bool, output: FloatArray, prefilter: FloatArray,
    prefilter_state: FloatArray, prefilter_inputs: FloatArray,
) -> None:  # fmt: skip
    """The filtered regressor's steady-state step: ``output`` holds every order's ``(W, y)``.

    :meth:`~fracpin.regressors.filtered.FilteredRegressor.update_trusted`'s
    arithmetic on its arrays, for the state ``(q, v)`` and the torque held
    over the period that ended at it; the other arguments are
    :meth:`FusedStep.filter_arrays` (``columns`` empty for a projection
    matrix; ``armature``, the known rotor inertias, empty for none;
    ``prefilter`` ``(pole, b0, b1)`` or empty).
    """
    nv, dim = last.shape
    momentum_beta_kernel(static, q, v, pair, kinematics)
    head = u[:, :dim]
    if columns.size:
        filter_input_columns(pair[0], pair[1], columns, inv_dt, last, head, False)
    else:
        filter_input_matrix(pair[0], pair[1], projection, inv_dt, last, head, False)
    for i in range(nv):
        u[i, dim] = tau_held[i]
    if armature.size:
        for i in range(nv):
            u[i, dim] -= armature[i] * (v[i] - previous_v[i]) * inv_dt
    for i in range(nv):
        previous_v[i] = v[i]
    modal_step(poles, weights, modes, held, u.reshape(-1), output, foh)
    if prefilter.size:
        cascade_step(
            output.reshape(-1), prefilter[0], prefilter[1], prefilter[2], prefilter_state,
            prefilter_inputs,
        )  # fmt: skip


@numba.njit(cache=True, nogil=True)
def adapt_step(
    index: int, theta: FloatArray, Yts: FloatArray, Y: FloatArray, s: FloatArray,
    a_r: FloatArray, theta_next: FloatArray, residual: FloatArray, work: FloatArray,
    tau: FloatArray,
    output: FloatArray, least_squares: bool, P_inv: FloatArray, P_next: FloatArray,
    gamma: FloatArray, diagonal: bool, dt: float, midpoint: FloatArray, KD: FloatArray,
    known_armature: FloatArray,
) -> int:  # fmt: skip
    r"""Order ``index``'s midpoint adaptation step, then the torque; see :func:`composite_step`.

    The first ten arguments are this step's (the estimate, :math:`Y^Ts`,
    the Slotine–Li regressor, the surface's ``s`` and :math:`\ddot q_r`,
    where the new estimate, the residual and the torque go, the gain's
    scratch), then the filter bank's ``output`` and :meth:`FusedStep.gain_arrays`.
    """
    nv, dim = Y.shape
    bank = output.reshape(output.shape[0], nv, dim + 1)
    W = bank[index, :, :dim]
    y = bank[index, :, dim]
    if least_squares:
        ok = midpoint_least_squares_step(
            P_inv, P_next, W, y, theta, Yts, dt, work, midpoint, theta_next, residual
        )
        if not ok:
            return NOT_SPD
    else:
        midpoint_constant_step(gamma, diagonal, W, y, theta, Yts, dt, midpoint, work, theta_next)
    if not feedback_torque(Y, theta_next, KD, s, a_r, known_armature, tau):
        return NOT_FINITE
    return DONE


@numba.njit(_SIGNATURE, cache=True, nogil=True)
def composite_step(
    q: FloatArray, v: FloatArray, tau_held: FloatArray, index: int, theta: FloatArray,
    Yts: FloatArray, Y: FloatArray, s: FloatArray, a_r: FloatArray, theta_next: FloatArray,
    residual: FloatArray, work: FloatArray, tau: FloatArray,
    static: FloatArray, pair: FloatArray, kinematics: FloatArray, columns: np.ndarray,
    projection: FloatArray, inv_dt: float, last: FloatArray, u: FloatArray,
    armature: FloatArray, previous_v: FloatArray, poles: FloatArray, weights: FloatArray,
    modes: FloatArray, held: FloatArray, foh: bool, output: FloatArray, prefilter: FloatArray,
    prefilter_state: FloatArray, prefilter_inputs: FloatArray,
    least_squares: bool, P_inv: FloatArray, P_next: FloatArray, gamma: FloatArray,
    diagonal: bool, dt: float, midpoint: FloatArray, KD: FloatArray, known_armature: FloatArray,
) -> int:  # fmt: skip
    """One steady-state step: :func:`filter_step`, then :func:`adapt_step` with order ``index``.

    This step's arrays first, then :meth:`FusedStep.filter_arrays` and
    :meth:`FusedStep.gain_arrays` (the objects' own arrays).

    Returns:
        :data:`DONE`; :data:`NOT_SPD` (the least-squares information matrix
        is not numerically positive definite: ``theta_next`` not set, the
        averages in ``midpoint[1]``, no torque); :data:`NOT_FINITE` (the
        torque or the estimate is not finite).
    """
    filter_step(
        q, v, tau_held, static, pair, kinematics, columns, projection, inv_dt, last, u,
        armature, previous_v, poles, weights, modes, held, foh, output, prefilter,
        prefilter_state, prefilter_inputs,
    )  # fmt: skip
    return adapt_step(
        index, theta, Yts, Y, s, a_r, theta_next, residual, work, tau, output, least_squares,
        P_inv, P_next, gamma, diagonal, dt, midpoint, KD, known_armature,
    )  # fmt: skip


class FusedStep:
    """When and how a composite controller's step runs as :func:`composite_step`.

    Args:
        controller: A :class:`~fracpin.controllers.composite.CompositeAdaptiveController`
            (which imports this module, hence untyped here); its objects keep
            their state, this one holds none of its own.
    """

    def __init__(self, controller: Any) -> None:
        self.controller = controller
        filtered = controller.filtered
        regressor = filtered.regressor
        engines = filtered.bank._engines
        engine = engines[0] if len(engines) == 1 else None
        self.available = bool(
            filtered._compiled
            and not filtered._coulomb
            and getattr(regressor, "_static", None) is not None
            and not regressor._extended
            and engine is not None
            and getattr(engine, "compiled", False)
            and hasattr(controller.adaptation, "midpoint_buffers")
            and controller.delay == 0
            and controller.predictor is None
            and controller.surface._compiled
        )
        if not self.available:
            return
        self._engine: Any = engine
        columns = filtered._columns
        self._columns = (
            np.zeros(0, dtype=np.int64) if columns is None else np.ascontiguousarray(columns)
        )
        matrix = filtered._matrix
        self._projection = np.zeros((0, 0)) if matrix is None else matrix
        self._armature = np.zeros(0) if filtered._armature is None else filtered._armature
        prefilter = filtered.prefilter
        self._prefilter = (
            np.zeros(0)
            if prefilter is None
            else np.array([prefilter.pole, prefilter.b0, prefilter.b1])
        )
        self._empty = np.zeros((0, 0))

    def ready(self) -> bool:
        """Whether the coming step can be fused (filters and adaptation under way, no sampling)."""
        ctrl = self.controller
        filtered = ctrl.filtered
        prefilter = filtered.prefilter
        return (
            filtered._started
            and (prefilter is None or prefilter._state is not None)
            and ctrl.adaptation.fused
            and ctrl.selector.skips_next()
            and ctrl.history.paired() is not None
        )

    def filter_arrays(self) -> tuple[Any, ...]:
        """:func:`filter_step`'s arrays after this step's ``(q, v, tau_held)``: the objects' own.

        Read anew at every step: some of these arrays are replaced between steps.
        """
        filtered, engine = self.controller.filtered, self._engine
        regressor, prefilter = filtered.regressor, filtered.prefilter
        state, inputs = self._empty, self._empty
        if prefilter is not None and prefilter._state is not None and prefilter._inputs is not None:
            state, inputs = prefilter._state, prefilter._inputs
        return (
            regressor._static, regressor._pair, regressor._work, self._columns, self._projection,
            1.0 / filtered.dt, filtered._last, filtered._input, self._armature,
            filtered._previous_v, engine._poles, engine._out, engine._state, engine._held,
            engine.foh, filtered._output, self._prefilter, state, inputs,
        )  # fmt: skip

    def gain_arrays(self) -> tuple[Any, ...]:
        """:func:`adapt_step`'s gain arrays (after the bank's ``output``): the gain's own.

        Read anew at every step (``P^-1`` and its spare trade places).
        """
        ctrl = self.controller
        gain = ctrl.adaptation
        return (
            gain.kind == "least_squares", gain.P_inv, gain._spare, gain._gamma_kernel,
            gain._Gamma_diag is not None, gain.dt, gain._midpoint.data, ctrl._KD,
            ctrl._armature_or_none,
        )  # fmt: skip

    def __call__(self, ref: TrackingState, Y: FloatArray, Yts: FloatArray, t: float) -> FloatArray:
        """Run the step; return the torque [N m] (the controller's estimate is advanced).

        Raises:
            SimulationDiverged: The torque or the estimate is not finite.
        """
        ctrl = self.controller
        gain = ctrl.adaptation
        index = ctrl.selector.skip()
        theta_next, work, residual = gain.midpoint_buffers(ctrl.nv)
        tau = np.empty(ctrl.nv)
        status = composite_step(
            ref.q, ref.v, ctrl.history.paired(), index, ctrl._theta, Yts, Y, ref.s, ref.a_r,
            theta_next, residual, work, tau, *self.filter_arrays(), *self.gain_arrays(),
        )  # fmt: skip
        self._engine.tick()
        if status == NOT_SPD:  # the staged path's numpy solve on the same averages
            ctrl._theta = gain.midpoint_fallback(ctrl._theta, (ctrl.nv, ctrl.dim))
            return ctrl.torque(Y, ref, t)
        if gain.kind == "least_squares":
            gain.accept_midpoint()
        ctrl._theta = theta_next
        if status == NOT_FINITE:
            ctrl._diverged(t, ref, tau)
        return tau


__all__ = [
    "DONE",
    "NOT_FINITE",
    "NOT_SPD",
    "FusedStep",
    "adapt_step",
    "composite_step",
    "filter_step",
]
