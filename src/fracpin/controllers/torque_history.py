r"""The torques of the last periods: a state measured late, paired with the torque that produced it.

A sensor that delivers at :math:`t_k` the state measured at :math:`t_{k-d}`
(``delay`` :math:`d` whole samples) makes the identification filters see the
state of :math:`t_{k-d}`; the torque that brought it about is the one held
over :math:`[t_{k-d-1}, t_{k-d}]`, i.e. applied :math:`d + 1` periods ago, not
the last one. :class:`TorqueHistory` keeps the last :math:`d + 1` applied
torques (the command of each update, replaced by what the plant actually
applied when the loop reports it) and hands the identification the right one.
Before the run has produced it (the first :math:`d` samples) there is none,
and the filters restart from the next sample.

Example:
    >>> history = TorqueHistory(nv=6, delay=1)
    >>> tau_prev = history.paired()      # None at first: restart the filters
    >>> history.push(tau)                # after update: the command held from now
    >>> history.replace_last(tau_sat)    # the torque the plant actually got
"""

from __future__ import annotations

from collections import deque

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ParameterError
from ..types import FloatArray
from ..validation import as_vector, check_count


class TorqueHistory:
    """The last ``delay + 1`` applied torques.

    Args:
        nv: Number of joints.
        delay: Measurement delay [samples] of the states the controller gets.

    Raises:
        ParameterError: ``delay`` is not an integer >= 0.
    """

    def __init__(self, nv: int, delay: int = 0) -> None:
        self.nv = int(nv)
        self.delay = check_count(delay, "delay")
        self._torques: deque[FloatArray] = deque(maxlen=self.delay + 1)

    def reset(self) -> None:
        """Forget every torque (a new run)."""
        self._torques.clear()

    def paired(self) -> FloatArray | None:
        """The torque held over the period that ended at the measured sample; ``None`` before."""
        torques = self._torques
        return torques[0] if len(torques) == self.delay + 1 else None

    def held_since(self) -> list[FloatArray]:
        """The ``delay`` torques held since the measured sample, oldest first; ``[]`` before."""
        torques = self._torques
        return list(torques)[1:] if len(torques) == self.delay + 1 else []

    def push(self, tau: ArrayLike) -> None:
        """Record the command just computed, held until the next sample (copied)."""
        self._torques.append(np.array(tau, dtype=float))

    def replace_last(self, tau: ArrayLike) -> None:
        """Replace the last command by the torque the plant actually got (copied).

        Raises:
            DimensionError: ``tau`` is not of shape (nv,).
            ParameterError: No command yet (call after an update).
        """
        applied = as_vector(tau, self.nv, "tau").copy()
        if not self._torques:
            raise ParameterError(
                "notify_applied_torque before the first update: there is no command to replace",
                name="tau", value=applied, expected="call after update",
            )  # fmt: skip
        self._torques[-1] = applied


__all__ = ["TorqueHistory"]
