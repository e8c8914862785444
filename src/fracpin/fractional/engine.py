r"""State-update kernels shared by the single filters and the filter bank.

An engine holds the state of one or more linear discrete filters for a flat
vector of ``n_channels`` channels and advances it by one sample. All engines
follow one convention: :meth:`advance` receives the input of the interval
:math:`[t_k, t_{k+1})` and writes the outputs at :math:`t_{k+1}`.

:class:`ModalEngine` is the sum-of-exponentials kernel. Its state is scaled
so that the input enters with a unit coefficient, and the direct term rides
on an extra state row that holds the current input; one step is then three
passes over a ``(modes + 1, channels)`` array and no temporary:

.. code-block:: python

    z[m] = u
    np.matmul(W, z, out=y)       # W = [weights, direct] per output
    z[:m] *= a[:, None]          # decay
    z[:m] += u                   # the input, unit gain after scaling

With first-order hold a second input row carries the previous sample.

Compiled update (the default). :func:`~fracpin.fractional.modal_kernel.modal_step`
does the output and the update of every mode in one pass over the state
(one read and one write of each entry, no call overhead per block), with the
arithmetic of the plain recursion; states below ``TINY`` are flushed every
``period`` steps as below. ``compiled=False`` selects the numpy paths.

Fused update (numpy). Numpy needs two passes for ``z = a z + u``; one BLAS rank-one
update (``dger``) does ``w += g u^T`` in one. Within a period of
``R`` steps the engine stores :math:`w = a^{-j} z` (per mode) instead of
:math:`z`: the update is then ``w += a^{-(j+1)} u`` (one ``dger``), the output
uses the weights :math:`W a^j` (a table of ``R`` matrices), and at the end of
the period :math:`z = a^R w` restores the true state. The channels are split
in column blocks of at most 8,192 state entries, so that BLAS never spawns
threads (on a busy machine a threaded ``dger`` costs milliseconds). ``R`` keeps
:math:`a_{min}^{-R} \le 10^{100}`; rounding is that of the plain recursion
(a contribution lost in ``w`` is one that has decayed below machine precision).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
import scipy.linalg.blas

from ..types import FloatArray
from .modal_kernel import flush_tiny, modal_step

TINY = 1e-200
"""States smaller than this are set to zero now and then (subnormals are slow)."""

_MAX_PERIOD = 64
_BLOCK_ELEMENTS = 8192  # OpenBLAS runs ger/gemv on one thread below ~9216 elements
_dger = scipy.linalg.blas.dger


def foh_gains(rates: FloatArray) -> tuple[FloatArray, FloatArray]:
    r"""First-order-hold input gains of modes :math:`\dot x = -r x + u` over one sample.

    With the input going linearly from :math:`u_0` to :math:`u_1`,
    :math:`x(1) = e^{-r} x(0) + \beta_0 u_0 + \beta_1 u_1`, where
    :math:`\beta_0 = \int_0^1 s e^{-rs} ds` and
    :math:`\beta_0 + \beta_1 = (1 - e^{-r})/r`.

    Args:
        rates: Rates :math:`r > 0` [1/sample].

    Returns:
        ``(beta0, beta1)``.
    """
    r = np.asarray(rates, dtype=float)
    zoh = -np.expm1(-r) / np.where(r > 0.0, r, 1.0)
    small = r < 0.1
    rs = np.where(small, r, 0.0)
    # beta0 = sum_n (-r)^n / (n! (n + 2)); 13 terms reach rounding for r < 0.1.
    series = np.zeros_like(rs)
    term = np.ones_like(rs)
    for n in range(13):
        series += term / (n + 2)
        term = term * -rs / (n + 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        exact = (zoh - np.exp(-r)) / r
    beta0 = np.where(small, series, exact)
    return beta0, zoh - beta0


@dataclass
class ModalEngine:
    """Diagonal (sum-of-exponentials) filters sharing one input.

    Output ``j`` is ``y_j = sum_i W[j, i] z_i + W[j, m] u (+ W[j, m+1] u_prev)``,
    then each mode decays and takes the input: ``z_i <- a_i z_i + u``.

    Attributes:
        poles: Decay factors, shape ``(m,)``.
        out: Output matrix, ``(n_out, m + 1)``, or ``(n_out, m + 2)`` with ``foh``.
        foh: Whether the previous input enters the output.
        n_channels: Channels filtered in parallel.
        fused: Use the blocked update (see the module docstring) when the poles allow it.
        compiled: Use the compiled one-pass update (then ``fused`` is not used).
    """

    poles: FloatArray
    out: FloatArray
    foh: bool
    n_channels: int
    fused: bool = True
    compiled: bool = True

    def __post_init__(self) -> None:
        m = self.poles.size
        self._m = m
        if self.compiled:
            self._poles = np.ascontiguousarray(self.poles, dtype=float)
            self._out = np.ascontiguousarray(self.out, dtype=float)
            self._state = np.zeros((m, self.n_channels))
            self._held = np.zeros(self.n_channels)
        self._decay = np.ascontiguousarray(self.poles[:, None])
        rows = m + (2 if self.foh else 1)
        # Column blocks small enough that every BLAS call stays single-threaded
        # (threaded level-2 BLAS stalls badly on a busy machine).
        n_blocks = max(1, -(-rows * self.n_channels // _BLOCK_ELEMENTS))
        edges = np.linspace(0, self.n_channels, n_blocks + 1).round().astype(int)
        self._slices = [slice(int(a), int(b)) for a, b in itertools.pairwise(edges) if b > a]
        if self.compiled:
            self._slices = []
        self._z = [np.zeros((rows, s.stop - s.start)) for s in self._slices]
        # A mode with zero input loses a factor a_min a step: keep every state
        # above the subnormal range by flushing those below TINY every block of
        # `period` steps, with a_min**period >= 1e-100.
        smallest = float(np.min(self.poles)) if m else 1.0
        decades = -np.log10(max(smallest, 1e-300))
        self._period = int(min(_MAX_PERIOD, max(1, 100.0 // max(decades, 1e-3))))
        self._phase = 0
        self._fused = self.fused and not self.compiled and m > 0 and self._period >= 2
        if self._fused:
            steps = np.arange(self._period)
            powers = self.poles[None, :] ** steps[:, None]
            self._tables = [
                np.ascontiguousarray(np.concatenate([self.out[:, :m] * p, self.out[:, m:]], axis=1))
                for p in powers
            ]
            self._gains = [self.poles ** -(k + 1.0) for k in steps]
            self._period_decay = np.ascontiguousarray((self.poles**self._period)[:, None])

    @property
    def n_out(self) -> int:
        """Number of outputs (filter orders)."""
        return int(self.out.shape[0])

    def reset(self) -> None:
        """Zero the state and the previous input."""
        for z in self._z:
            z.fill(0.0)
        if self.compiled:
            self._state.fill(0.0)
            self._held.fill(0.0)
        self._phase = 0

    def tick(self) -> None:
        """Count one compiled step (:func:`~fracpin.fractional.modal_kernel.modal_step`).

        Every ``period`` steps the states below ``TINY`` are flushed to zero;
        a caller that runs ``modal_step`` itself on this engine's arrays
        calls this after it.
        """
        self._phase += 1
        if self._phase == self._period:
            self._phase = 0
            flush_tiny(self._state, TINY)

    def advance(self, u: FloatArray, y: FloatArray) -> None:
        """Advance one sample: ``u`` is ``(n_channels,)``, ``y`` ``(n_out, n_channels)``."""
        if self.compiled:
            modal_step(self._poles, self._out, self._state, self._held, u, y, self.foh)
            self.tick()
            return
        m, phase = self._m, self._phase
        for cols, z in zip(self._slices, self._z, strict=True):
            uc = u[cols]
            z[m] = uc
            modes = z[:m]
            if self._fused:
                np.matmul(self._tables[phase], z, out=y[:, cols])
                _dger(1.0, uc, self._gains[phase], a=modes.T, overwrite_a=1)
            else:
                np.matmul(self.out, z, out=y[:, cols])
                modes *= self._decay
                modes += uc
            if self.foh:
                z[m + 1] = uc
        self._phase = phase + 1
        if self._phase == self._period:
            self._phase = 0
            for z in self._z:
                modes = z[:m]
                if self._fused:
                    modes *= self._period_decay
                np.copyto(modes, 0.0, where=np.abs(modes) < TINY)


@dataclass
class DenseEngine:
    """General state-space filter ``x <- F x + G1 u + G0 u_prev``, ``y = C x + D1 u + D0 u_prev``.

    Attributes:
        F: State transition, ``(n, n)``.
        G1: Gain of the current input, ``(n,)``.
        G0: Gain of the previous input (first-order hold), ``(n,)`` or None.
        C: Output row, ``(n,)``.
        D1: Direct gain of the current input.
        D0: Direct gain of the previous input.
        n_channels: Channels filtered in parallel.
    """

    F: FloatArray
    G1: FloatArray
    G0: FloatArray | None
    C: FloatArray
    D1: float
    D0: float
    n_channels: int

    def __post_init__(self) -> None:
        self._x = np.zeros((self.F.shape[0], self.n_channels))
        self._u_prev = np.zeros(self.n_channels)

    n_out = 1

    def reset(self) -> None:
        """Zero the state."""
        self._x.fill(0.0)
        self._u_prev.fill(0.0)

    def advance(self, u: FloatArray, y: FloatArray) -> None:
        """Advance one sample with input ``u``; write ``y`` (``(1, n_channels)``)."""
        x = self.F @ self._x + np.outer(self.G1, u)
        if self.G0 is not None:
            x += np.outer(self.G0, self._u_prev)
        self._x = x
        y[0] = self.C @ x + self.D1 * u + self.D0 * self._u_prev
        self._u_prev[...] = u


__all__ = ["DenseEngine", "ModalEngine", "foh_gains"]
