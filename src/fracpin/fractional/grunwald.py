r"""Grünwald–Letnikov (GL) scheme for :math:`D^\alpha y + \lambda y = \lambda u`: the baseline.

The GL derivative :math:`D^\alpha y(t_n) \approx \Delta t^{-\alpha}\sum_{j=0}^{n} w_j y_{n-j}`,
with :math:`w_0 = 1`, :math:`w_j = w_{j-1}(1 - (\alpha+1)/j)`, taken implicitly
(backward) gives

.. math::

    y_n = \frac{\mu u_n - \sum_{j=1}^{n} w_j y_{n-j}}{1 + \mu},
    \qquad \mu = \lambda \Delta t^\alpha.

It is first-order accurate (the step response errs by ~6e-2 in the first
samples at ``dt = 1e-3``, ``lam = 120``) and, with full memory, its cost and
memory grow linearly with the number of samples. The short-memory principle
keeps only the last ``memory`` samples (cost fixed, error growing with the
truncated tail :math:`\sum_{j>L} w_j`). ``u`` is taken as the input at the
end of the period (for a held input the same value), so the hold option does
not apply.
"""

from __future__ import annotations

import numpy as np

from ..types import FloatArray


def gl_coefficients(alpha: float, n: int) -> FloatArray:
    r"""The first ``n + 1`` Grünwald–Letnikov coefficients :math:`(-1)^j \binom{\alpha}{j}`.

    Args:
        alpha: Order.
        n: Last index.

    Returns:
        ``w[0..n]`` with ``w[0] = 1``; for ``0 < alpha < 1`` the others are negative.
    """
    factors = 1.0 - (alpha + 1.0) / np.arange(1, n + 1)
    return np.concatenate([[1.0], np.cumprod(factors)])


class GrunwaldEngine:
    """GL filter state for ``n_channels`` channels (full or short memory).

    Args:
        alpha: Order, in (0, 1].
        mu: ``lam * dt**alpha``.
        n_channels: Channels filtered in parallel.
        memory: Samples of history kept (None: all of them).
    """

    n_out = 1

    def __init__(self, alpha: float, mu: float, n_channels: int, memory: int | None) -> None:
        self.alpha = alpha
        self.mu = mu
        self.memory = memory
        self.n_channels = n_channels
        capacity = memory if memory is not None else 1024
        self._set_weights(capacity)
        self._history = np.zeros((2 * capacity if memory else capacity, n_channels))
        self._count = 0

    def _set_weights(self, capacity: int) -> None:
        # Stored reversed and contiguous, so that w[n:0:-1] is a plain slice
        # (a negative-stride vector would keep numpy off BLAS).
        self._capacity = capacity
        self._reversed = np.ascontiguousarray(gl_coefficients(self.alpha, capacity)[::-1])

    def _window_weights(self, n: int) -> FloatArray:
        """``w_n, ..., w_1``."""
        return self._reversed[self._capacity - n : self._capacity]

    @property
    def held(self) -> int:
        """Samples of history currently held per channel."""
        return self._count if self.memory is None else min(self._count, self.memory)

    def reset(self) -> None:
        """Forget the history."""
        self._history.fill(0.0)
        self._count = 0

    def advance(self, u: FloatArray, y: FloatArray) -> None:
        """Advance one sample with input ``u``; write ``y`` (``(1, n_channels)``)."""
        n = self._count
        if self.memory is None:
            if n >= self._history.shape[0]:
                grown = np.zeros((2 * self._history.shape[0], self.n_channels))
                grown[:n] = self._history
                self._history = grown
                self._set_weights(grown.shape[0])
            window = self._history[:n]
            coefficients = self._window_weights(n)
            row = n
        else:
            size = self.memory
            slot = n % size
            window = self._history[slot : slot + size]
            coefficients = self._window_weights(size)
            row = slot
        memory_term = coefficients @ window
        out = (self.mu * u - memory_term) / (1.0 + self.mu)
        y[0] = out
        self._history[row] = out
        if self.memory is not None:
            self._history[row + self.memory] = out
        self._count = n + 1


__all__ = ["GrunwaldEngine", "gl_coefficients"]
