"""Recording of a simulation: per-step rows and diagnostics in preallocated arrays.

:class:`Recorder` holds one array per recorded quantity (state, desired
state, torque, parameter estimate, controller diagnostics), filled row by row
by :func:`~fracpin.simulation.simulator.simulate`, and turns the rows done into a
:class:`~fracpin.simulation.result.SimulationResult`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ..types import Controller, FloatArray
from .result import SimulationResult
from .setup import SimulationSetup

#: Diagnostics keys of the controller protocol recorded in their own fields.
_DIAG_FIELDS = ("s", "e_i", "pe", "alpha", "V")
#: Diagnostics not recorded: ``e`` (q ⊖ q_d) is computed after the run from q and q_d.
_SKIPPED = frozenset({"e"})
#: Other diagnostics are recorded in ``extras`` when at most this many numbers.
_MAX_EXTRA_SIZE = 64


class Recorder:
    """Preallocated per-step arrays, filled row by row.

    Args:
        setup: The run's validated arguments (sizes, steps, ``dt`` [s], limits).
        controller: The controller, whose ``theta`` (if any) is recorded.
    """

    def __init__(self, setup: SimulationSetup, controller: Controller) -> None:
        rows = setup.nsteps + 1
        nq, nv = setup.nq, setup.nv
        self.rows = rows
        self.t = np.arange(rows, dtype=float) * setup.dt
        self.q = np.empty((rows, nq))
        self.v = np.empty((rows, nv))
        self.q_d = np.empty((rows, nq))
        self.v_d = np.empty((rows, nv))
        self.tau = np.empty((rows, nv))
        saturates = setup.limits is not None or setup.plant_limits is not None
        self.tau_cmd = np.empty((rows, nv)) if saturates else None
        measured = setup.sensor is not None
        self.q_measured = np.empty((rows, nq)) if measured else None
        self.v_measured = np.empty((rows, nv)) if measured else None
        theta = getattr(controller, "theta", None)
        self.has_theta = theta is not None
        size = np.asarray(theta).size if theta is not None else 0
        self.theta = np.empty((rows, size))
        self.diag: dict[str, FloatArray] = {}
        self.diag_keys: list[str] = []

    def init_diagnostics(self, diagnostics: Mapping[str, Any] | None) -> None:
        """Allocate one array per numeric diagnostic, shaped after the first step.

        Args:
            diagnostics: The controller's diagnostics after its first update.
        """
        if not diagnostics:
            return
        for key, value in diagnostics.items():
            if key in _SKIPPED:
                continue
            try:
                array = np.asarray(value, dtype=float)
            except (TypeError, ValueError):
                continue
            if key not in _DIAG_FIELDS and array.size > _MAX_EXTRA_SIZE:
                continue
            self.diag[key] = np.full((self.rows, *array.shape), np.nan)
            self.diag_keys.append(key)

    def result(
        self, rows: int, setup: SimulationSetup, metadata: dict[str, Any], complete: bool
    ) -> SimulationResult:
        """The first ``rows`` rows as a :class:`SimulationResult`.

        Args:
            rows: Number of rows filled.
            setup: The run's validated arguments.
            metadata: The result's metadata.
            complete: Whether the run reached its duration.

        Returns:
            The recorded run, with copies of the arrays.
        """
        nv = setup.nv
        diag = {key: value[:rows] for key, value in self.diag.items()}

        def field(key: str, shape: tuple[int, ...]) -> FloatArray:
            value = diag.pop(key, None)
            free = key == "e_i"  # any per-step shape: (nv,), (n_orders, nv)...
            if value is None or (
                not free and (value.ndim != 1 + len(shape) or value.shape[1:] != shape)
            ):
                if value is not None:  # unexpected shape: keep it as an extra
                    diag[key] = value
                return np.full((rows, *shape), np.nan)
            return value

        s = field("s", (nv,))
        e_i = field("e_i", (nv,))
        alpha = field("alpha", ())
        V = field("V", ())
        pe = diag.pop("pe", None)
        if pe is None or pe.ndim > 2:
            if pe is not None:
                diag["pe"] = pe
            pe = np.zeros((rows, 0))
        elif pe.ndim == 1:
            pe = pe[:, None]
        extras = dict(diag)
        if self.tau_cmd is not None:
            extras["tau_command"] = self.tau_cmd[:rows]
        if self.q_measured is not None and self.v_measured is not None:
            extras["q_measured"] = self.q_measured[:rows]
            extras["v_measured"] = self.v_measured[:rows]
        q, q_d = self.q[:rows], self.q_d[:rows]
        if setup.vector_space:
            e = q - q_d
        else:
            difference = setup.robot.difference
            e = np.array([difference(b, a) for a, b in zip(q, q_d, strict=True)]).reshape(rows, nv)
        return SimulationResult(
            t=self.t[:rows].copy(), q=q.copy(), v=self.v[:rows].copy(), q_d=q_d.copy(),
            v_d=self.v_d[:rows].copy(), tau=self.tau[:rows].copy(),
            theta=self.theta[:rows].copy(), e_i=e_i.copy(), s=s.copy(), alpha=alpha.copy(),
            pe=pe.copy(), V=V.copy(), metadata=metadata, complete=complete,
            theta_true=setup.theta_true, e=e, extras={k: v.copy() for k, v in extras.items()},
        )  # fmt: skip


__all__ = ["Recorder"]
