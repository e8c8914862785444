r"""Stretches of a closed-loop run in one compiled call: controller, plant and recording.

From Python, a step of :func:`~fracpin.simulate` costs tens of microseconds
however small the arm (the trajectory row, the controller's dozen compiled
kernels and the plant's four stages each pay their call), so the paper's
2-link case ran at ~0.5 s of wall time per simulated second. When the loop is
made only of fracpin's own compiled parts — the composite controller on
joints of the compiled description, fracpin's compiled plant
(``PinocchioPlant(..., engine="compiled")``), no sensor, an analytic
trajectory — :class:`CompiledRun` runs the steps where nothing but
arithmetic happens in one call of
:func:`~fracpin.simulation.run_kernel.run_steps`: the compiled sliding
surface, Slotine–Li regressor, filters
(:func:`~fracpin.controllers.fused_step.filter_step`), the order selector's
sampling, the adaptation step and the torque
(:func:`~fracpin.controllers.fused_step.adapt_step`), the diagnostics, the
saturation, the plant's RK4 steps and the recording of the rows. It stops
before any step that needs Python — the order selector's refresh (its
eigenvalues and choice, one step in a hundred), a progress-bar update, a
non-finite surface — and :func:`~fracpin.simulate` runs that one as usual,
so every check, error and message is the ordinary loop's.

The kernels are those of the ordinary loop, in the same order; the sums of
the projections (:math:`Y^Ts`, :math:`Y_{std}E`, the selector's
:math:`W^TW`, :math:`W\hat\theta - y`, ``V``) run in index order where
numpy may group them otherwise, so a run agrees with the ordinary loop's to
rounding (tests: 1e-10 relative over a run).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..controllers.composite import CompositeAdaptiveController
from ..types import FloatArray
from .recorder import Recorder
from .run_kernel import DIVERGED, NOT_FINITE, STAGED, run_steps
from .setup import SimulationSetup


class CompiledRun:
    """Runs the arithmetic-only stretches of a loop in :func:`~.run_kernel.run_steps`.

    Built by :meth:`build` for a loop it covers; holds only the loop's
    constants: the state stays in the controller's, the plant's and the
    recorder's arrays.
    """

    def __init__(
        self, controller: CompositeAdaptiveController, plant: Any, recorder: Recorder,
        dt: float, limits: FloatArray | None, speed2: float, theta_true: FloatArray | None,
    ) -> None:  # fmt: skip
        self.controller = controller
        self.plant = plant
        self.dt = dt
        self.speed2 = speed2
        ctrl, fused = controller, controller._fused
        lam = ctrl.surface._diagonal
        if lam is None:  # FusedStep.available says it is there (a diagonal gain)
            raise ValueError("a compiled run needs the compiled sliding surface")
        self._lam = lam
        self._rows = np.empty((7, ctrl.nv))
        self._Y = np.empty((ctrl.nv, ctrl.dim))
        self._Yts = np.empty(ctrl.dim)
        self._theta_next = np.empty(ctrl.dim)
        self._limits = np.zeros(0) if limits is None else np.ascontiguousarray(limits, float)
        self._theta_true = np.zeros(0) if theta_true is None else theta_true
        self._alphas = [float(a) for a in ctrl.alphas]
        selector = ctrl.selector
        self._noise = len(self._alphas) > 1 and selector.criterion == "noise"
        self._recorder = recorder
        self._columns_out: tuple[Any, ...] = ()
        self._records = (recorder.q, recorder.v, recorder.q_d, recorder.v_d, recorder.tau)
        self._theta_rec = recorder.theta
        self._tau_cmd = np.zeros((0, 0)) if recorder.tau_cmd is None else recorder.tau_cmd
        self._fused = fused

    @classmethod
    def build(
        cls, setup: SimulationSetup, controller: object, recorder: Recorder, batched: bool
    ) -> CompiledRun | None:
        """The compiled run of this loop, or ``None`` when a part of it needs Python."""
        if type(controller) is not CompositeAdaptiveController or not controller._fused.available:
            return None
        plant = setup.plant
        kernel = getattr(plant, "kernel_arrays", None)
        if not batched or setup.sensor is not None or kernel is None or kernel(setup.dt) is None:
            return None
        if not recorder.has_theta or recorder.theta.shape[1] != controller.dim:
            return None
        return cls(
            controller, plant, recorder, setup.dt, setup.limits, setup.max_speed**2,
            controller.theta_true,
        )  # fmt: skip

    def ready(self) -> bool:
        """Whether the next step can run compiled (the controller's steady state)."""
        return self._fused.ready()

    def run(self, k: int, k_end: int, chunk: tuple[FloatArray, ...], row0: int) -> tuple[int, int]:
        """Run steps from ``k`` (before ``k_end``); return the first step not done and why."""
        ctrl, fused = self.controller, self._fused
        # the objects' own arrays, which build() and ready() checked are there
        selector, engine = ctrl.selector, fused._engine
        regressor = ctrl.filtered.regressor
        table, work, stages, q, v, h, substeps = self.plant.kernel_arrays(self.dt)
        if not self._columns_out:  # the recorder's diagnostics exist after the first step
            self._columns_out = self._diagnostic_columns()
        counters = np.array(
            [selector._count, selector._stride, selector._refresh, selector.index,
             engine._phase, engine._period], dtype=np.int64,
        )  # fmt: skip
        index = selector.index
        gain: Any = ctrl.adaptation  # an AdaptationGain: FusedStep.available checked it
        _, gain_work, residual = gain.midpoint_buffers(ctrl.nv)
        theta = ctrl._theta.copy()
        held_torque = np.array(ctrl.history.paired(), dtype=float)
        done, stop = run_steps(
            k, k_end, counters, chunk[0], chunk[1], chunk[2], row0, self._lam,
            self._rows, regressor._slotine_li, regressor._slotine_li_work, self._Y, self._Yts,
            held_torque, theta, self._theta_next, residual, gain_work, self._theta_true,
            np.ascontiguousarray(selector.pe, dtype=float), self._alphas[index], selector.Q,
            selector.residual, selector._decay, selector._stride * selector.dt, self._noise,
            self._limits, table, work, stages, q, v, h, substeps, self.speed2, *self._records,
            self._theta_rec, self._tau_cmd, *self._columns_out, *fused.filter_arrays(),
            *fused.gain_arrays(),
        )  # fmt: skip
        selector._count = int(counters[0])
        engine._phase = int(counters[4])
        ctrl._theta = theta
        if done > k:  # the controller's state as after an update at step done - 1
            ctrl.history.replace_last(held_torque)
            self._diagnostics(done - 1, index, theta)
        return int(done), int(stop)

    def _diagnostic_columns(self) -> tuple[Any, ...]:
        """The recorder's columns of the controller's diagnostics (empty: not recorded)."""
        diag = self._recorder.diag
        empty1, empty2 = np.zeros(0), np.zeros((0, 0))

        def column(key: str, ndim: int) -> FloatArray:
            value = diag.get(key)
            return (
                value
                if value is not None and value.ndim == ndim
                else (empty1 if ndim == 1 else empty2)
            )

        return (
            column("s", 2), column("e_i", 2), column("pe", 2), column("alpha", 1),
            column("order_index", 1), column("theta_error", 2), column("V", 1),
        )  # fmt: skip

    def _diagnostics(self, k: int, index: int, theta: FloatArray) -> None:
        """The controller's ``diagnostics`` as its update at step ``k`` leaves them."""
        ctrl = self.controller
        rows = self._rows
        W, y = ctrl.filtered.outputs(index)
        last: dict[str, Any] = {
            "e": rows[0].copy(), "s": rows[2].copy(), "e_i": W @ theta - y,
            "pe": ctrl.selector.pe.copy(), "alpha": self._alphas[index],
            "order_index": float(index),
        }  # fmt: skip
        V = self._columns_out[6]
        if ctrl.theta_true is not None:
            last["theta_error"] = theta - ctrl.theta_true
            if V.size:
                last["V"] = float(V[k])
        ctrl._last = last


__all__ = ["DIVERGED", "NOT_FINITE", "STAGED", "CompiledRun"]
