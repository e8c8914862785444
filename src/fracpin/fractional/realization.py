"""From ``(alpha, lam, dt, method, options)`` to a discrete realisation and its engine.

This is the one place that knows every method: the single filter and the
bank both ask :func:`realize` for a :class:`Realization`, then create engines
for their channel count.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..types import FloatArray
from ..validation import positive_scalar
from .engine import DenseEngine, ModalEngine
from .grunwald import GrunwaldEngine
from .oustaloup import close_loop, discretize_state_space, oustaloup_state_space
from .soe import DEFAULT_HORIZON, DEFAULT_TOL, SOEDesign, design_soe


@dataclass(frozen=True)
class Realization:
    """A discrete filter, ready to instantiate for any number of channels.

    Attributes:
        poles: Discrete poles (empty for ``"gl"``).
        weights: Weights of the discrete modes under ZOH (empty for ``"gl"``).
        direct: Direct gain.
        n_modes: State modes per channel (``"gl"``: samples of memory, 0 = unbounded).
        design: The SOE design, or None.
        modal: The SOE design again (``"soe"``), whose modes the bank stacks; else None.
        factory: Builds the engine for a channel count.
    """

    poles: FloatArray
    weights: FloatArray
    direct: float
    n_modes: int
    design: Any
    modal: SOEDesign | None
    factory: Callable[[int], Any]

    def engine(self, n_channels: int) -> Any:
        """A fresh engine (state at rest) for ``n_channels`` channels."""
        return self.factory(n_channels)


def modal_engine(designs: list[SOEDesign], n_channels: int) -> ModalEngine:
    """One :class:`ModalEngine` running several SOE designs (same hold) on the same input.

    The modes are stacked; the output matrix is block-diagonal, one row per design.
    """
    foh = designs[0].hold == "foh"
    sizes = [d.n_modes for d in designs]
    total = sum(sizes)
    out = np.zeros((len(designs), total + (2 if foh else 1)))
    start = 0
    for row, (design, size) in enumerate(zip(designs, sizes, strict=True)):
        out[row, start : start + size] = design.weights
        out[row, total] = design.direct
        if foh:
            out[row, total + 1] = design.direct_prev
        start += size
    poles = np.concatenate([d.poles for d in designs])
    return ModalEngine(poles=poles, out=out, foh=foh, n_channels=n_channels)


def _soe(alpha: float, lam: float, dt: float, hold: str, options: dict[str, Any]) -> Realization:
    tol = DEFAULT_TOL if options["tol"] is None else positive_scalar(options["tol"], "tol")
    horizon = options["horizon"]
    samples = (
        DEFAULT_HORIZON
        if horizon is None
        else max(1, round(positive_scalar(horizon, "horizon") / dt))
    )
    max_modes = _positive_int(options["max_modes"], "max_modes")
    design = design_soe(alpha, lam * dt**alpha, tol, int(samples), max_modes, hold)
    return Realization(
        poles=design.poles,
        weights=design.weights,
        direct=design.direct,
        n_modes=design.n_modes,
        design=design,
        modal=design,
        factory=lambda n: modal_engine([design], n),
    )


def realize(
    alpha: float, lam: float, dt: float, method: str, *, hold: str, **options: Any
) -> Realization:
    """Discrete realisation of ``lam/(s^alpha + lam)`` sampled every ``dt`` by ``method``.

    Args:
        alpha: Order, in (0, 1] (already checked).
        lam: Gain, > 0 (already checked).
        dt: Period [s], > 0 (already checked).
        method: ``"soe"``, ``"gl"`` or ``"oustaloup"``.
        hold: ``"zoh"`` or ``"foh"``.
        **options: The method options of :class:`~fracpin.fractional.FractionalLowPass`.

    Returns:
        The realisation.
    """
    if method == "soe":
        return _soe(alpha, lam, dt, hold, options)
    if method == "gl":
        return _grunwald(alpha, lam, dt, options["memory"])
    return _oustaloup(alpha, lam, dt, hold, options)


def _positive_int(value: Any, name: str) -> int:
    try:
        ok = not isinstance(value, bool) and int(value) == value and value >= 1
    except (TypeError, ValueError, OverflowError):
        ok = False
    if not ok:
        raise ParameterError(
            f"{name} must be a positive integer, got {value!r}",
            name=name,
            value=value,
            expected="integer >= 1",
        )
    return int(value)


def _grunwald(alpha: float, lam: float, dt: float, memory: int | None) -> Realization:
    length = None if memory is None else _positive_int(memory, "memory")
    mu = lam * dt**alpha
    empty = np.zeros(0)
    return Realization(
        poles=empty,
        weights=empty,
        direct=mu / (1.0 + mu),
        n_modes=0 if length is None else length,
        design=None,
        modal=None,
        factory=lambda n: GrunwaldEngine(alpha, mu, n, length),
    )


def _oustaloup(
    alpha: float, lam: float, dt: float, hold: str, options: dict[str, Any]
) -> Realization:
    n_pairs = _positive_int(options["n_pairs"], "n_pairs")
    band = options["band"]
    try:
        w_b, w_h = (positive_scalar(w, "band") for w in band)
    except TypeError as exc:
        raise ParameterError(
            f"band must be a pair (w_b, w_h) [rad/s], got {band!r}",
            name="band",
            value=band,
            expected="0 < w_b < w_h",
        ) from exc
    if not w_b < w_h:
        raise ParameterError(
            f"band must satisfy w_b < w_h, got {band!r}",
            name="band",
            value=band,
            expected="0 < w_b < w_h",
        )
    if options["refined"] and alpha >= 1.0:
        raise ParameterError(
            "the refined Oustaloup approximation needs alpha < 1",
            name="alpha",
            value=alpha,
            expected="(0, 1) with refined=True",
        )
    system = close_loop(oustaloup_state_space(alpha, (w_b, w_h), n_pairs, options["refined"]), lam)
    F, G1, G0 = discretize_state_space(system, dt, hold)
    # Modal view of the ZOH kernel h_j = C F^j G (+ D at j = 0), for information.
    F_zoh, G_zoh, _ = discretize_state_space(system, dt, "zoh")
    eigenvalues, vectors = np.linalg.eig(F_zoh)
    weights = (system.C @ vectors) * np.linalg.solve(vectors, G_zoh)
    real = bool(np.all(np.abs(eigenvalues.imag) < 1e-12))
    return Realization(
        poles=eigenvalues.real if real else eigenvalues,
        weights=weights.real if real else weights,
        direct=system.D,
        n_modes=F.shape[0],
        design=None,
        modal=None,
        factory=lambda n: DenseEngine(F, G1, G0, system.C, system.D, 0.0, n),
    )


__all__ = ["Realization", "modal_engine", "realize"]
