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
    "i8(f8[:, ::1], f8[:], f8[:], f8[:, :, :], f8[:, ::1],"  # momentum and beta
    " i8[::1], f8[:, ::1], f8, f8[:, ::1], f8[:, ::1], f8[:], f8[::1], f8[::1],"  # filter input
    " f8[::1], f8[:, ::1], f8[:, ::1], f8[::1], b1, f8[:, ::1],"  # bank
    " f8[::1], f8[:, ::1], f8[:, ::1], i8,"  # prefilter, order
    " b1, f8[:, ::1], f8[:, ::1], f8[:, ::1], b1, f8[:], f8[:], f8, f8[:, ::1], f8[:, :, ::1],"
    " f8[::1], f8[::1],"  # gain
    " f8[:, :], f8[:, ::1], f8[:], f8[:], f8[::1], f8[::1])"  # torque
)


@numba.njit(cache=True, nogil=True)
def filter_step(
    static: FloatArray, q: FloatArray, v: FloatArray, pair: FloatArray, kinematics: FloatArray,
    columns: np.ndarray, projection: FloatArray, inv_dt: float, last: FloatArray,
    u: FloatArray, tau_held: FloatArray, armature: FloatArray, previous_v: FloatArray,
    poles: FloatArray, weights: FloatArray, modes: FloatArray, held: FloatArray, foh: bool,
    output: FloatArray,
    prefilter: FloatArray, prefilter_state: FloatArray, prefilter_inputs: FloatArray,
) -> None:  # fmt: skip
    """The filtered regressor's steady-state step: ``output`` holds every order's ``(W, y)``.

    :meth:`~fracpin.regressors.filtered.FilteredRegressor.update_trusted`'s
    arithmetic on its arrays (``columns`` empty for a projection matrix;
    ``armature``, the known rotor inertias, empty for none; ``prefilter``
    ``(pole, b0, b1)`` or empty).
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
    output: FloatArray, index: int,
    least_squares: bool, P_inv: FloatArray, P_next: FloatArray, gamma: FloatArray,
    diagonal: bool, theta: FloatArray, Yts: FloatArray, dt: float, work: FloatArray,
    midpoint: FloatArray, theta_next: FloatArray, residual: FloatArray,
    Y: FloatArray, KD: FloatArray, s: FloatArray, a_r: FloatArray, known_armature: FloatArray,
    tau: FloatArray,
) -> int:  # fmt: skip
    """Order ``index``'s midpoint adaptation step, then the torque; see :func:`composite_step`."""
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
    static: FloatArray, q: FloatArray, v: FloatArray, pair: FloatArray, kinematics: FloatArray,
    columns: np.ndarray, projection: FloatArray, inv_dt: float, last: FloatArray,
    u: FloatArray, tau_held: FloatArray, armature: FloatArray, previous_v: FloatArray,
    poles: FloatArray, weights: FloatArray, modes: FloatArray, held: FloatArray, foh: bool,
    output: FloatArray,
    prefilter: FloatArray, prefilter_state: FloatArray, prefilter_inputs: FloatArray,
    index: int,
    least_squares: bool, P_inv: FloatArray, P_next: FloatArray, gamma: FloatArray,
    diagonal: bool, theta: FloatArray, Yts: FloatArray, dt: float, work: FloatArray,
    midpoint: FloatArray, theta_next: FloatArray, residual: FloatArray,
    Y: FloatArray, KD: FloatArray, s: FloatArray, a_r: FloatArray, known_armature: FloatArray,
    tau: FloatArray,
) -> int:  # fmt: skip
    """One steady-state step: :func:`filter_step`, then :func:`adapt_step` with order ``index``.

    The arguments are the arrays of the staged path's objects (see
    :class:`FusedStep`).

    Returns:
        :data:`DONE`; :data:`NOT_SPD` (the least-squares information matrix
        is not numerically positive definite: ``theta_next`` not set, the
        averages in ``midpoint[1]``, no torque); :data:`NOT_FINITE` (the
        torque or the estimate is not finite).
    """
    filter_step(
        static, q, v, pair, kinematics, columns, projection, inv_dt, last, u, tau_held,
        armature, previous_v, poles, weights, modes, held, foh, output, prefilter,
        prefilter_state, prefilter_inputs,
    )  # fmt: skip
    return adapt_step(
        output, index, least_squares, P_inv, P_next, gamma, diagonal, theta, Yts, dt, work,
        midpoint, theta_next, residual, Y, KD, s, a_r, known_armature, tau,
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
        self._no_residual = np.zeros(0)  # the constant gain's (the kernels write none)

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

    def prefilter_arrays(self) -> tuple[FloatArray, FloatArray]:
        """The prefilter's state and previous inputs (empty without a prefilter)."""
        prefilter = self.controller.filtered.prefilter
        if prefilter is None or prefilter._state is None or prefilter._inputs is None:
            return self._empty, self._empty
        return prefilter._state, prefilter._inputs

    def __call__(self, ref: TrackingState, Y: FloatArray, Yts: FloatArray, t: float) -> FloatArray:
        """Run the step; return the torque [N m] (the controller's estimate is advanced).

        Raises:
            SimulationDiverged: The torque or the estimate is not finite.
        """
        ctrl = self.controller
        filtered, gain, engine = ctrl.filtered, ctrl.adaptation, self._engine
        regressor = filtered.regressor
        index = ctrl.selector.skip()
        theta_next, work, residual = gain.midpoint_buffers(ctrl.nv)
        least_squares = gain.kind == "least_squares"
        if not least_squares:
            residual = self._no_residual
        tau = np.empty(ctrl.nv)
        status = composite_step(
            regressor._static, ref.q, ref.v, regressor._pair, regressor._work,
            self._columns, self._projection, 1.0 / filtered.dt, filtered._last,
            filtered._input, ctrl.history.paired(), self._armature, filtered._previous_v,
            engine._poles, engine._out, engine._state, engine._held, engine.foh,
            filtered._output, self._prefilter, *self.prefilter_arrays(), index,
            least_squares, gain.P_inv, gain._spare, gain._gamma_kernel,
            gain._Gamma_diag is not None, ctrl._theta, Yts, gain.dt, work,
            gain._midpoint.data, theta_next, residual,
            Y, ctrl._KD, ref.s, ref.a_r, ctrl._armature_or_none, tau,
        )  # fmt: skip
        engine.tick()
        if status == NOT_SPD:  # the staged path's numpy solve on the same averages
            ctrl._theta = gain.midpoint_fallback(ctrl._theta, (ctrl.nv, ctrl.dim))
            return ctrl.torque(Y, ref, t)
        if least_squares:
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
