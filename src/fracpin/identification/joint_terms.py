r"""Per-joint terms linear in their parameters: viscous and Coulomb friction, armature.

Each joint ``j`` may add to its own torque

.. math:: \tau_{f,j} = f_{v,j}\,\dot q_j + f_{c,j}\,\operatorname{sign}(\dot q_j)
          + I_{a,j}\,\ddot q_j

(viscous [N m s/rad], Coulomb [N m], armature or reflected rotor inertia
[kg m²]), with :math:`\operatorname{sign}` smoothed to
:math:`\tanh(\dot q/\varepsilon)` (``coulomb_smoothing`` :math:`\varepsilon`,
default :data:`COULOMB_SMOOTHING`; 0 for the exact sign), so the regressor
gains one column per joint and term, non-zero only in that joint's row. For
the acceleration-free filtered regressor the input held over the period
:math:`[t_{k-1}, t_k]` is, like the rigid-body part,

- viscous: :math:`(\dot q_{k-1} + \dot q_k)/2` (trapezoid),
- Coulomb: :math:`(\operatorname{sign}\dot q_{k-1} + \operatorname{sign}\dot q_k)/2`,
- armature: :math:`(\dot q_k - \dot q_{k-1})/dt` (the derivative of the rotor
  momentum :math:`I_a \dot q`, never an acceleration),

filtered by the same filter as the rest.
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from ..types import FloatArray
from ..validation import positive_scalar

__all__ = ["COULOMB_SMOOTHING", "FRICTION_MODELS", "JointTerms", "coulomb_sign"]

COULOMB_SMOOTHING = 0.01
r""":math:`\varepsilon` of the Coulomb sign :math:`\tanh(v/\varepsilon)` [rad/s or m/s].

Real friction does not jump at rest, and both the trapezoid of the filtered
regressor and an RK4 plant are second-order accurate only for a smooth sign.
"""

FRICTION_MODELS = {
    "none": (),
    "viscous": ("viscous",),
    "coulomb": ("coulomb",),
    "viscous+coulomb": ("viscous", "coulomb"),
}
"""Friction models by name and the terms each one adds."""


def coulomb_sign(v: FloatArray, smoothing: float) -> FloatArray:
    r"""Return :math:`\tanh(v/\varepsilon)`, or ``sign(v)`` when ``smoothing`` is 0."""
    if smoothing == 0.0:
        return np.sign(v)
    return np.tanh(v * (1.0 / smoothing))


def friction_terms(friction: str | None) -> tuple[str, ...]:
    """Return the friction terms of a model name (``None`` means ``"none"``).

    Raises:
        ParameterError: Unknown name.
    """
    key = "none" if friction is None else friction
    if key not in FRICTION_MODELS:
        raise ParameterError(
            f"friction must be one of {list(FRICTION_MODELS)} or None, got {friction!r}",
            name="friction",
            value=friction,
            expected=list(FRICTION_MODELS),
        )
    return FRICTION_MODELS[key]


class JointTerms:
    r"""Regressor columns of the per-joint terms (friction and identified armature).

    Args:
        joint_names: Names of the joints (for the parameter names).
        friction: Friction model, a key of :data:`FRICTION_MODELS` or None.
        armature: Identify the armature (one column per joint).
        coulomb_smoothing: :math:`\varepsilon` [rad/s] of the Coulomb sign (0: exact sign).

    Attributes:
        kinds: The terms, e.g. ``("viscous", "coulomb", "armature")``.
        dim: Number of columns, ``len(kinds) * nv``, term by term then joint by joint.
        names: ``"<joint>.<term>"`` of each column.
    """

    def __init__(
        self,
        joint_names: list[str],
        friction: str | None,
        armature: bool,
        coulomb_smoothing: float = COULOMB_SMOOTHING,
    ) -> None:
        self.nv = len(joint_names)
        self.coulomb_smoothing = positive_scalar(
            coulomb_smoothing, "coulomb_smoothing", allow_zero=True
        )
        self.kinds: tuple[str, ...] = friction_terms(friction) + (("armature",) if armature else ())
        self.dim = len(self.kinds) * self.nv
        self.names = [f"{joint}.{kind}" for kind in self.kinds for joint in joint_names]

    def columns(self, v: FloatArray, a: FloatArray) -> FloatArray:
        """Torque regressor of the terms at one state, shape ``(nv, dim)``."""
        values = {
            "viscous": v,
            "coulomb": coulomb_sign(v, self.coulomb_smoothing),
            "armature": a,
        }
        return self.expand(np.stack([values[kind] for kind in self.kinds], axis=-1))

    def held_inputs(self, v: FloatArray, dt: float) -> FloatArray:
        """Filter inputs held over each period of a velocity sequence.

        Args:
            v: Joint velocities ``(N, nv)`` at the samples.
            dt: Sample period [s].

        Returns:
            ``(N - 1, nv, len(kinds))``: row ``k`` is held over ``[t_k, t_k+1]``.
        """
        out = np.empty((v.shape[0] - 1, self.nv, len(self.kinds)))
        for i, kind in enumerate(self.kinds):
            if kind == "viscous":
                out[:, :, i] = 0.5 * (v[1:] + v[:-1])
            elif kind == "coulomb":
                sign = coulomb_sign(v, self.coulomb_smoothing)
                out[:, :, i] = 0.5 * (sign[1:] + sign[:-1])
            else:
                out[:, :, i] = np.diff(v, axis=0) / dt
        return out

    def expand(self, per_joint: FloatArray) -> FloatArray:
        """Map ``(..., nv, len(kinds))`` per-joint values to ``(..., nv, dim)`` columns."""
        shape = per_joint.shape[:-2]
        out = np.zeros((*shape, self.nv, self.dim))
        rows = np.arange(self.nv)
        for i in range(len(self.kinds)):
            out[..., rows, i * self.nv + rows] = per_joint[..., :, i]
        return out

    def split(self, values: FloatArray) -> dict[str, FloatArray]:
        """Split a ``(dim,)`` vector into ``{kind: (nv,)}``; missing kinds are zeros."""
        out = {kind: np.zeros(self.nv) for kind in ("viscous", "coulomb", "armature")}
        for i, kind in enumerate(self.kinds):
            out[kind] = np.asarray(values[i * self.nv : (i + 1) * self.nv], dtype=float).copy()
        return out
