r"""The raised cosine: the desired trajectory of the paper's case study (eq. 29).

A trajectory is any callable ``traj(t) -> (q_d, v_d, a_d)`` (:class:`~fracpin.types.Trajectory`).
:class:`Cosine` produces *joint angles*, one per degree of freedom, measured
from the robot's neutral configuration; given an array of ``N`` times it
returns three ``(N, n)`` arrays, for batch regressors. For continuous joints
wrap it in :class:`~fracpin.trajectories.ManifoldTrajectory`.

Example:
    >>> traj = Cosine(amplitude=[np.pi / 6, np.pi / 4], frequency=1.0)
    >>> q_d, v_d, a_d = traj(0.0)      # at rest at q = 0
    >>> Q, V, A = traj(np.linspace(0.0, 1.0, 11))   # (11, 2) each
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..errors import DimensionError
from ..types import FloatArray, Triple
from ..validation import as_vector, positive_scalar
from .joint_trajectory import JointTrajectory, as_floats

__all__ = ["Cosine"]


def _broadcast(values: dict[str, ArrayLike]) -> tuple[int, dict[str, FloatArray]]:
    arrays = {}
    for name, value in values.items():
        array = as_floats(value, name)
        if array.ndim > 1:
            raise DimensionError(
                f"{name} must be a scalar or a vector, got shape {array.shape}",
                name=name,
                expected="scalar or (n,)",
                got=array.shape,
            )
        arrays[name] = array
    sizes = {a.size for a in arrays.values() if a.ndim == 1}
    if len(sizes) > 1:
        shapes = {name: a.shape for name, a in arrays.items()}
        raise DimensionError(
            f"per-joint arguments must have the same length, got {shapes}",
            name="amplitude",
            expected="equal lengths",
            got=shapes,
        )
    n = sizes.pop() if sizes else 1
    return n, {name: as_vector(np.broadcast_to(a, (n,)), n, name) for name, a in arrays.items()}


class Cosine(JointTrajectory):
    r"""Per-joint raised cosine, the desired trajectory of the paper's case study.

    .. math::
        q_{d,i}(t) = o_i + A_i \bigl(1 - \cos(2\pi f_i t + \varphi_i)\bigr)

    With the default phase 0 it starts at rest at ``q = offset``
    (:math:`\dot q_d(0) = 0`, :math:`\ddot q_d(0) = A_i (2\pi f_i)^2`) and
    swings between ``offset`` and ``offset + 2 amplitude``. This is the form
    of Slotine and Li's two-link example (:math:`30°(1-\cos 2\pi t)`,
    :math:`45°(1-\cos 2\pi t)`), taken here as the paper's eq. (29).

    Args:
        amplitude: :math:`A_i` [rad], scalar or ``(n,)``.
        frequency: :math:`f_i` [Hz], scalar or ``(n,)``, > 0.
        offset: :math:`o_i` [rad], scalar or ``(n,)``.
        phase: :math:`\varphi_i` [rad], scalar or ``(n,)``.
    """

    def __init__(
        self,
        amplitude: ArrayLike,
        frequency: ArrayLike,
        offset: ArrayLike = 0.0,
        phase: ArrayLike = 0.0,
    ) -> None:
        self.n, arrays = _broadcast(
            {"amplitude": amplitude, "frequency": frequency, "offset": offset, "phase": phase}
        )
        for value in arrays["frequency"]:
            positive_scalar(value, "frequency")
        self.amplitude = arrays["amplitude"]
        self.frequency = arrays["frequency"]
        self.offset = arrays["offset"]
        self.phase = arrays["phase"]
        freqs = np.unique(self.frequency)
        self.period = 1.0 / float(freqs[0]) if freqs.size == 1 else float("inf")

    def evaluate(self, t: FloatArray) -> Triple:
        """Return ``(Q, V, A)``, each ``(N, n)``, at the ``N`` times ``t`` [s]."""
        w = 2.0 * np.pi * self.frequency
        arg = np.outer(t, w) + self.phase
        q = self.offset + self.amplitude * (1.0 - np.cos(arg))
        v = self.amplitude * w * np.sin(arg)
        a = self.amplitude * w**2 * np.cos(arg)
        return q, v, a

    def __repr__(self) -> str:
        return (
            f"Cosine(amplitude={self.amplitude.tolist()}, frequency={self.frequency.tolist()},"
            f" offset={self.offset.tolist()}, phase={self.phase.tolist()})"
        )
