r"""Several fractional orders applied to the same multichannel input in one step.

:class:`FilterBank` holds one :class:`~fracpin.fractional.FractionalLowPass`
design per order and returns all outputs stacked on a leading axis. With
``method="soe"`` the modes of every order share one state array and one
update (a single ``(orders, modes + 1) @ (modes + 1, channels)`` product), so
three orders cost little more than one.

Example:
    >>> bank = FilterBank([0.5, 0.8, 1.0], lam=120.0, dt=1e-3)
    >>> y = bank.step(np.ones((7, 44)))   # y.shape == (3, 7, 44)
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import ParameterError
from ..validation import check_order, positive_scalar
from .lowpass import FractionalLowPass
from .realization import modal_engine
from .sampled import SampledFilter


class FilterBank(SampledFilter):
    r"""Filters :math:`\lambda/(s^{\alpha_i} + \lambda)` for several orders, one vectorised step.

    Args:
        alphas: Orders, each in (0, 1] (a scalar means one order).
        lam: Gain :math:`\lambda` [s^-alpha], > 0, shared by all orders.
        dt: Sample period [s], > 0.
        method: As for :class:`~fracpin.fractional.FractionalLowPass`.
        shape: Input shape; None: fixed by the first call.
        **options: Other options of :class:`~fracpin.fractional.FractionalLowPass`
            (``tol``, ``hold``, ``horizon``, ``max_modes``, ``memory``, ...).

    Attributes:
        alphas: The orders, shape ``(n_orders,)``.
        filters: One (unused for stepping) single filter per order, exposing its design.

    :meth:`step` returns an array of shape ``(n_orders, *u.shape)`` whose
    ``i``-th slice equals what ``filters[i].step(u)`` would return.
    """

    def __init__(
        self,
        alphas: ArrayLike,
        lam: float,
        dt: float,
        method: str = "soe",
        *,
        shape: tuple[int, ...] | int | None = None,
        **options: Any,
    ) -> None:
        orders = np.atleast_1d(np.asarray(alphas, dtype=object))
        if orders.ndim != 1 or orders.size == 0:
            raise ParameterError(
                f"alphas must be a non-empty list of orders, got {alphas!r}",
                name="alphas",
                value=alphas,
                expected="orders in (0, 1]",
            )
        self.alphas = np.array([check_order(a, "alphas") for a in orders])
        self.lam = positive_scalar(lam, "lam")
        self.dt = positive_scalar(dt, "dt")
        self.method = method
        self.filters = [
            FractionalLowPass(a, self.lam, self.dt, method, **options) for a in self.alphas
        ]
        self.hold = self.filters[0].hold
        super().__init__(shape, len(self.filters))

    @property
    def n_orders(self) -> int:
        """Number of orders."""
        return len(self.filters)

    @property
    def n_modes(self) -> list[int]:
        """State modes per channel of each order."""
        return [f.n_modes for f in self.filters]

    def _make_engines(self, n_channels: int) -> list[Any]:
        modal = [f.realization.modal for f in self.filters]
        if all(m is not None for m in modal):
            return [modal_engine([m for m in modal if m is not None], n_channels)]
        return [f.realization.engine(n_channels) for f in self.filters]

    def __repr__(self) -> str:
        return (
            f"FilterBank(alphas={self.alphas.tolist()}, lam={self.lam:g}, dt={self.dt:g},"
            f" method={self.method!r}, n_modes={self.n_modes})"
        )


__all__ = ["FilterBank"]
