"""The search space of ``fracpin tune``: the ``[tune]`` table, as a unit cube.

Each entry of ``[tune]`` names an experiment key:

- a scalar key takes ``{low = .., high = .., log = false}``: the value itself;
- a vector key (``Gamma``, ``Lambda``, ``KD``) takes ``{scale_low = ..,
  scale_high = .., log = true, per_element = false}``: factors multiplying
  the experiment's own value of the key (its default when the file gives
  none), one common factor or one per element.

:class:`SearchSpace` maps the unit cube ``[0, 1]^d`` to experiments (each
coordinate linear in the value, or in its logarithm with ``log = true``), so
that the optimiser sees one scale for every dimension, and places the
experiment's own values (clipped into the bounds) as the starting point.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ExperimentFileError
from ..types import FloatArray
from .experiment_file import ExperimentConfig, check_value, key_spec

__all__ = ["Dimension", "SearchSpace"]

_SCALAR_FIELDS = {"low", "high", "log"}
_VECTOR_FIELDS = {"scale_low", "scale_high", "log", "per_element"}


@dataclass(frozen=True)
class Dimension:
    """One coordinate of the search.

    Attributes:
        key: ExperimentConfig key.
        element: Element index of a per-element scale, else None.
        low: Lower bound (of the value, or of the scale factor).
        high: Upper bound.
        log: Whether the coordinate is linear in the logarithm.
        scale: Whether it is a factor on the experiment's own value.
    """

    key: str
    element: int | None
    low: float
    high: float
    log: bool
    scale: bool

    @property
    def name(self) -> str:
        """Column name: ``lam_f``, ``Gamma_scale`` or ``Gamma_scale[2]``."""
        name = f"{self.key}_scale" if self.scale else self.key
        return name if self.element is None else f"{name}[{self.element}]"

    def value(self, u: float) -> float:
        """The value (or factor) at unit coordinate ``u`` in [0, 1]."""
        u = min(max(float(u), 0.0), 1.0)
        if self.log:
            return float(math.exp(math.log(self.low) + u * math.log(self.high / self.low)))
        return float(self.low + u * (self.high - self.low))

    def unit(self, value: float) -> float:
        """The unit coordinate of ``value``, clipped into [0, 1]."""
        if self.log:
            u = math.log(value / self.low) / math.log(self.high / self.low)
        else:
            u = (value - self.low) / (self.high - self.low)
        return min(max(u, 0.0), 1.0)


class SearchSpace:
    """The ``[tune]`` table of a file, over its base experiment.

    Args:
        tables: Key -> bounds table, as read from ``[tune]``.
        base: The experiment whose keys are tuned.
        own: Key -> the base experiment's own (resolved) value of each vector key
            that the file leaves at its default, e.g. the controller's Γ diagonal.

    Raises:
        ExperimentFileError: An unknown key or bound, bounds that are not
            ``0 < low < high`` (log) or ``low < high``, a non-numeric key, or a
            per-element scale of a key whose own value is a full matrix.
    """

    def __init__(
        self,
        tables: Mapping[str, Any],
        base: ExperimentConfig,
        own: Mapping[str, Any] | None = None,
    ) -> None:
        if not tables:
            raise ExperimentFileError(
                "the experiment file has no [tune] table: nothing to tune"
                " (e.g. [tune] lam_f = {low = 10.0, high = 300.0, log = true})",
                key="tune",
            )
        self.base = base
        self.defaults: dict[str, Any] = dict(own or {})
        self.own: dict[str, Any] = {}
        self.dims: list[Dimension] = []
        for key, table in tables.items():
            self._add(key, table, (own or {}).get(key))

    def _add(self, key: str, table: Any, own: Any) -> None:
        source = "[tune]"
        spec = key_spec(key, source)
        if not spec.numeric:
            raise ExperimentFileError(
                f"{source}: {key} is not a number and cannot be tuned", key=key
            )
        if not isinstance(table, Mapping):
            raise ExperimentFileError(
                f"{source}: {key} must be a table such as"
                + (
                    " {scale_low = 1e-3, scale_high = 10.0, log = true, per_element = false}"
                    if spec.vector
                    else " {low = 10.0, high = 300.0, log = true}"
                )
                + f", got {table!r}",
                key=key,
                value=table,
            )
        allowed = _VECTOR_FIELDS if spec.vector else _SCALAR_FIELDS
        unknown = sorted(set(table) - allowed)
        if unknown:
            raise ExperimentFileError(
                f"{source}: {key} has unknown bound {unknown[0]!r};"
                f" use {', '.join(sorted(allowed))}",
                key=key,
                known=sorted(allowed),
            )
        prefix = "scale_" if spec.vector else ""
        low: Any = table.get(prefix + "low")
        high: Any = table.get(prefix + "high")
        log = table.get("log", spec.vector)
        if not isinstance(log, bool) or not _numbers(low, high) or not low < high:
            raise ExperimentFileError(
                f"{source}: {key} needs numbers {prefix}low < {prefix}high and log = true|false,"
                f" got {table!r}",
                key=key,
                value=table,
            )
        if (log or spec.vector) and low <= 0:
            raise ExperimentFileError(
                f"{source}: {key} needs {prefix}low > 0 (log scale or factor), got {low!r}",
                key=key,
                value=table,
            )
        if not spec.vector:
            check_value(key, float(low), source)
            check_value(key, float(high), source)
            self.dims.append(Dimension(key, None, float(low), float(high), log, False))
            return
        per_element = table.get("per_element", False)
        if not isinstance(per_element, bool):
            raise ExperimentFileError(
                f"{source}: {key}.per_element must be true or false, got {per_element!r}", key=key
            )
        value = getattr(self.base, key)
        value = own if value is None else value
        array = np.asarray(value, dtype=float)
        if array.ndim == 2:
            if not np.allclose(array, np.diag(np.diag(array))):
                raise ExperimentFileError(
                    f"{source}: the default {key} is a full matrix; give {key} (a number or"
                    " one per element) in [experiment] to tune it",
                    key=key,
                )
            array = np.diag(array)
        self.own[key] = array
        elements = range(array.size) if per_element and array.ndim == 1 else [None]
        for element in elements:
            self.dims.append(Dimension(key, element, float(low), float(high), log, True))

    @property
    def dim(self) -> int:
        """Number of coordinates."""
        return len(self.dims)

    @property
    def names(self) -> list[str]:
        """Coordinate names, in order."""
        return [d.name for d in self.dims]

    def start(self) -> FloatArray:
        """Unit coordinates of the base experiment's own values (clipped into the bounds)."""
        u = []
        for d in self.dims:
            if d.scale:
                u.append(d.unit(1.0))
                continue
            value = getattr(self.base, d.key)
            value = self.defaults.get(d.key) if value is None else value
            if value is None:
                raise ExperimentFileError(
                    f"[tune]: {d.key} has no value to start from; give it in [experiment]",
                    key=d.key,
                )
            u.append(d.unit(float(value)))
        return np.asarray(u, dtype=float)

    def baseline(self) -> tuple[dict[str, Any], dict[str, float]]:
        """The base experiment's own values (exactly, not through the unit cube) and coordinates.

        Returns:
            Key -> value (as :meth:`values` gives them) and coordinate name -> value or factor.
        """
        values: dict[str, Any] = {}
        coordinates: dict[str, float] = {}
        for d, u in zip(self.dims, self.start(), strict=True):
            if d.scale:
                own = self.own[d.key]
                values[d.key] = float(own) if own.ndim == 0 else [float(v) for v in own]
                coordinates[d.name] = 1.0
            else:
                value = getattr(self.base, d.key)
                values[d.key] = float(self.defaults[d.key] if value is None else value)
                coordinates[d.name] = values[d.key]
            del u
        return values, coordinates

    def values(self, u: FloatArray) -> dict[str, Any]:
        """ExperimentConfig key -> tuned value at unit coordinates ``u``."""
        out: dict[str, Any] = {}
        factors: dict[str, np.ndarray] = {}
        for d, ui in zip(self.dims, np.asarray(u, dtype=float), strict=True):
            x = d.value(ui)
            if not d.scale:
                out[d.key] = x
                continue
            own = self.own[d.key]
            f = factors.setdefault(d.key, np.ones(own.shape))
            if d.element is None:
                f[...] = x
            else:
                f[d.element] = x
        for key, f in factors.items():
            value = self.own[key] * f
            out[key] = float(value) if value.ndim == 0 else [float(v) for v in value]
        return out

    def coordinates(self, u: FloatArray) -> dict[str, float]:
        """Coordinate name -> value or factor at ``u`` (the columns of ``trials.csv``)."""
        return {d.name: d.value(ui) for d, ui in zip(self.dims, np.asarray(u), strict=True)}

    def experiment(self, u: FloatArray) -> ExperimentConfig:
        """The base experiment with the values at ``u``."""
        return self.base.replace(**self.values(u))


def _numbers(*values: Any) -> bool:
    return all(
        isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) for v in values
    )
