r"""Online choice of the fractional order: champion and challengers, refereed by least squares.

Derivation and details: docs/order-choice.md (the documentation).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numba
import numpy as np

from ..errors import ParameterError
from ..records import Record, record_type
from ..types import FloatArray
from ..validation import check_choice, positive_scalar
from .gains.cholesky import cholesky_solve

#: Criterion codes (``counters[CRITERION]``).
CONTRACTION, EXCITATION = 0, 1
#: The criteria by name.
CRITERIA = {"contraction": CONTRACTION, "excitation": EXCITATION}

#: Time after a change of order before its tenure's rate starts being measured [s].
SETTLE = 0.1
#: A challenger's tenure ends early once its :math:`V` exceeds this factor of its start.
ABORT = 1.2
#: Most champion tenures between two challenges (doubling from 1 while it keeps winning).
MAX_HOLDS = 8
#: Under ``"contraction"``, the ``pe`` diagnostic is refreshed every this many refreshes.
PE_EVERY = 5
#: Ridge of the referee, relative to :math:`\operatorname{tr}Q/\dim`.
RIDGE = 1e-6

SelectorRecord = record_type(
    "SelectorRecord",
    ("Q", "b", "canon", "pe", "score", "work", "theta_ls", "metric", "counters", "settings"),
)
"""An order selector's state: every order's forgotten information ``Q`` ``(n, dim, dim)``,
the referee's ``b`` :math:`= \\int e^{-\\mu(t-\\tau)} W^Ty\\,d\\tau` ``(dim,)``, the orders'
visiting order ``canon`` (decreasing order), their ``pe`` at the last refresh, ``score``
(the last contraction rate of each order [1/s], NaN before its first tenure; under
``"excitation"`` the PE measure), scratch ``work`` ``(2, dim, dim)``, the referee's estimate
``theta_ls`` and the tenure's ``metric`` ``(dim, dim)``, ``counters`` (int64, :data:`COUNT`
...) and ``settings`` (:data:`DT` ...)."""

#: ``counters`` entries.
(COUNT, STRIDE, REFRESH, INDEX, CRITERION, REFEREE, CHAMPION, CHALLENGER, POINTER, HOLDS,
 HELD, REFRESHES) = range(12)  # fmt: skip
#: (the order in use, the champion, the last challenger, the next one to visit in
#: ``canon``, the champion's tenures between challenges and those held since the last).
#: ``settings`` entries: period [s], forgetting factor per sample, dwell time [s],
#: hysteresis, start of the tenure [s], V at the start of its measure, time of that
#: start [s] (NaN: not yet), the champion's last rate, the challenger's (NaN: none) [1/s],
#: the forgetting factor over :data:`PE_EVERY` samples.
(DT, DECAY, DWELL, HYSTERESIS, START_T, START_V, START_VT, RATE_BEFORE,
 RATE_CHALLENGER, DECAY_SPARSE) = range(10)  # fmt: skip


@numba.njit(cache=True)
def new_selector_record(
    Q: FloatArray, b: FloatArray, canon: np.ndarray, pe: FloatArray, score: FloatArray,
    work: FloatArray, theta_ls: FloatArray, metric: FloatArray, counters: np.ndarray,
    settings: FloatArray,
) -> Record:  # fmt: skip
    """A :data:`SelectorRecord` of these arrays (compiled constructor)."""
    return SelectorRecord(Q, b, canon, pe, score, work, theta_ls, metric, counters, settings)


@numba.njit(cache=True, nogil=True)
def selector_update(
    record: Record, t: float, W: FloatArray, y: FloatArray, theta: FloatArray
) -> int:
    r"""Account for this sample and return the index of the order to use.

    Args:
        record: The :data:`SelectorRecord`.
        t: Time [s].
        W: Every order's filtered regressor ``(n, nv, dim)``.
        y: Every order's filtered torque ``(n, nv)`` [N m].
        theta: The estimate before this sample's update.
    """
    counters = record.counters
    if math.isnan(record.settings[START_T]):
        record.settings[START_T] = t
    count = counters[COUNT]
    counters[COUNT] = count + 1
    if count % counters[STRIDE] == 0:
        _accumulate(record, W, y, count // counters[STRIDE])
    if count % counters[REFRESH] == 0 and count > 0:
        counters[REFRESHES] += 1
        n = W.shape[0]
        if counters[CRITERION] == EXCITATION or counters[REFRESHES] % PE_EVERY == 0:
            for j in range(n):
                record.pe[j] = np.linalg.eigvalsh(record.Q[j])[0]
        if n > 1:
            if counters[CRITERION] == EXCITATION:
                _excite(record, t)
            else:
                _contract(record, t, theta)
    return counters[INDEX]


@numba.njit(cache=True, nogil=True)
def _accumulate(record: Record, W: FloatArray, y: FloatArray, sample: int) -> None:
    """Forget and add this sample to the :math:`Q_j` (upper triangle, mirrored) and to b.

    Under ``"contraction"`` the orders other than the referee's feed only the ``pe``
    diagnostic: they take every :data:`PE_EVERY`-th sample, weighted as that many.
    """
    counters, settings = record.counters, record.settings
    referee = counters[REFEREE]
    sparse = counters[CRITERION] == CONTRACTION
    n, nv, dim = W.shape
    Q = record.Q
    total = np.empty(dim)
    for j in range(n):
        weight = counters[STRIDE] * settings[DT]
        decay = settings[DECAY]
        if sparse and j != referee:
            if sample % PE_EVERY:
                continue
            weight *= PE_EVERY
            decay = settings[DECAY_SPARSE]
        Qj, Wj = Q[j], W[j]
        for a in range(dim):  # loops over slices from 0: vectorised, same sums in i order
            m = dim - a
            tail = total[a:]
            tail[:] = 0.0
            for i in range(nv):
                w, row = Wj[i, a], Wj[i, a:]
                for c in range(m):
                    tail[c] += w * row[c]
            upper = Qj[a, a:]
            for c in range(m):
                value = upper[c] * decay + weight * tail[c]
                upper[c] = value
                Qj[a + c, a] = value
    weight, decay = counters[STRIDE] * settings[DT], settings[DECAY]
    b, Wr, yr = record.b, W[referee], y[referee]
    for a in range(dim):
        value = 0.0
        for i in range(nv):
            value += Wr[i, a] * yr[i]
        b[a] = b[a] * decay + weight * value


@numba.njit(cache=True, nogil=True)
def referee_estimate(record: Record, theta: FloatArray) -> bool:
    r"""``record.theta_ls``: the referee's ridge least squares (False before any data).

    :math:`(Q + \rho I)\,\theta_{LS} = b + \rho\hat\theta` with
    :math:`\rho =` :data:`RIDGE` :math:`\operatorname{tr}Q/\dim`: the directions the data
    do not yet fix stay at :math:`\hat\theta`.
    """
    Q = record.Q[record.counters[REFEREE]]
    dim = theta.size
    trace = 0.0
    for a in range(dim):
        trace += Q[a, a]
    if not trace > 0.0:
        return False
    rho = RIDGE * trace / dim
    A, U, x = record.work[0], record.work[1], record.theta_ls
    A[:, :] = Q
    for a in range(dim):
        A[a, a] += rho
        x[a] = record.b[a] + rho * theta[a]
    return cholesky_solve(A, U, x)  # in index order: the same bits on every machine


@numba.njit(cache=True, nogil=True)
def referee_distance(record: Record, theta: FloatArray) -> float:
    r""":math:`V = \tfrac12 d^TMd` of :math:`d = \hat\theta - \theta_{LS}` (``M``: the metric)."""
    x, M = record.theta_ls, record.metric
    dim = theta.size
    total = 0.0
    for a in range(dim):
        row = 0.0
        for c in range(dim):
            row += M[a, c] * (theta[c] - x[c])
        total += row * (theta[a] - x[a])
    return 0.5 * total


@numba.njit(cache=True, nogil=True)
def _contract(record: Record, t: float, theta: FloatArray) -> None:
    """Measure the tenure's contraction rate; at its end, decide who holds the next one."""
    counters, settings = record.counters, record.settings
    if not referee_estimate(record, theta):
        return
    if math.isnan(settings[START_V]):  # the tenure's measure starts once the change settled
        if t - settings[START_T] >= SETTLE:
            record.metric[:, :] = record.Q[counters[REFEREE]]  # one metric for the tenure
            V = referee_distance(record, theta)
            if V > 0.0 and math.isfinite(V):
                settings[START_V] = V
                settings[START_VT] = t
        return
    V = referee_distance(record, theta)
    if not (V > 0.0 and math.isfinite(V)):
        return
    index, champion = counters[INDEX], counters[CHAMPION]
    elapsed = t - settings[START_T]
    grown = index != champion and ABORT * settings[START_V] < V
    if not (elapsed >= settings[DWELL] or grown):
        return
    rate = math.log(V / settings[START_V]) / max(t - settings[START_VT], settings[DT])
    record.score[index] = rate
    next_index = champion
    if index != champion:  # a challenger's tenure: the champion's next one settles it
        settings[RATE_CHALLENGER] = rate
        counters[HELD] = 0
    else:
        counters[HELD] += 1
        if math.isnan(settings[RATE_CHALLENGER]):
            settings[RATE_BEFORE] = rate
        else:  # A/B/A: the challenger against the mean of the champion's tenures around it
            mean = 0.5 * (settings[RATE_BEFORE] + rate)
            if settings[RATE_CHALLENGER] < mean - (settings[HYSTERESIS] - 1.0) * abs(mean):
                champion = counters[CHALLENGER]
                counters[CHAMPION] = champion
                counters[HOLDS] = 1
                settings[RATE_BEFORE] = settings[RATE_CHALLENGER]
            else:
                settings[RATE_BEFORE] = rate
                if counters[POINTER] % record.canon.size == 0:  # a round lost: back off
                    counters[HOLDS] = min(2 * counters[HOLDS], MAX_HOLDS)
            settings[RATE_CHALLENGER] = math.nan
            counters[HELD] = 0
            next_index = champion
        if next_index == index and counters[HELD] >= counters[HOLDS]:
            next_index = _next_challenger(record)
            counters[CHALLENGER] = next_index
    counters[INDEX] = next_index
    settings[START_T] = t
    settings[START_V] = math.nan


@numba.njit(cache=True, nogil=True)
def _next_challenger(record: Record) -> int:
    """The next order after the champion's in decreasing order (cyclic)."""
    counters, canon = record.counters, record.canon
    n = canon.size
    for _ in range(n):
        j = canon[counters[POINTER] % n]
        counters[POINTER] += 1
        if j != counters[CHAMPION]:
            return j
    return counters[CHAMPION]


@numba.njit(cache=True, nogil=True)
def _excite(record: Record, t: float) -> None:
    """The paper's choice: past the dwell time, the best-excited order if it beats the current."""
    counters, settings, score = record.counters, record.settings, record.score
    score[:] = record.pe
    if t - settings[START_T] < settings[DWELL]:
        return
    best = 0
    for j in range(1, score.size):
        if score[j] > score[best]:
            best = j
    if best != counters[INDEX] and score[best] > settings[HYSTERESIS] * score[counters[INDEX]]:
        counters[INDEX] = best
        settings[START_T] = t


@numba.njit(cache=True, nogil=True)
def selector_reset(record: Record) -> None:
    """Forget all data and go back to the first order of ``canon``."""
    record.Q[:, :, :] = 0.0
    record.b[:] = 0.0
    record.pe[:] = 0.0
    record.score[:] = np.nan
    counters, settings = record.counters, record.settings
    first = record.canon[0]
    counters[COUNT] = 0
    counters[INDEX] = first
    counters[CHAMPION] = first
    counters[CHALLENGER] = -1
    counters[POINTER] = 1
    counters[HOLDS] = 1
    counters[HELD] = 0
    counters[REFRESHES] = 0
    for entry in (START_T, START_V, START_VT, RATE_BEFORE, RATE_CHALLENGER):
        settings[entry] = np.nan


class OrderSelector:
    r"""Choice among the orders of a filter bank (see the module for the criteria).

    Args:
        alphas: The orders of the bank (any listing: the choice does not depend on it).
        dim: Number of parameters (columns of W).
        dt: Control period [s].
        dwell_time: Length of a tenure: the shortest time between two changes of order [s].
        pe_forgetting: Forgetting rate :math:`\mu` of the information matrices and of
            the referee [1/s].
        sample_period: Period at which the data are accumulated [s].
        refresh_period: Period at which the criterion is evaluated [s].
        criterion: A name of :data:`CRITERIA`: ``"contraction"`` (champion and
            challengers, refereed by least squares) or ``"excitation"`` (the paper's
            largest :math:`\lambda_{\min}(Q_j)`).
        hysteresis: Factor (>= 1) by which a challenger's contraction rate (or, under
            ``"excitation"``, its PE measure) must beat the order in use.

    Attributes:
        pe: :math:`\lambda_{\min}(Q_j)` of every order at the last refresh.
        score: The last contraction rate of every order [1/s] (NaN: not yet held), or
            under ``"excitation"`` the PE measures.
        Q: Every order's forgotten information matrix.
        theta_ls: The referee's estimate at the last refresh (``"contraction"``).
        metric: The referee's information when the tenure's measure started: the
            metric of :math:`V` for the whole tenure.
        record: The :data:`SelectorRecord` (these arrays).
    """

    def __init__(
        self,
        alphas: Sequence[float],
        dim: int,
        dt: float,
        *,
        dwell_time: float = 0.5,
        pe_forgetting: float = 1.0,
        sample_period: float = 2e-3,
        refresh_period: float = 2e-2,
        criterion: str = "contraction",
        hysteresis: float = 1.1,
    ) -> None:
        self.alphas = [float(a) for a in alphas]
        self.dim = int(dim)
        self.dt = positive_scalar(dt, "dt")
        self.dwell_time = positive_scalar(dwell_time, "dwell_time", allow_zero=True)
        self.pe_forgetting = positive_scalar(pe_forgetting, "pe_forgetting", allow_zero=True)
        self.criterion = check_choice(criterion, tuple(CRITERIA), "criterion")
        self.hysteresis = positive_scalar(hysteresis, "hysteresis")
        if self.hysteresis < 1.0:
            raise ParameterError(
                f"hysteresis must be >= 1, got {hysteresis!r}",
                name="hysteresis",
                value=hysteresis,
                expected=">= 1",
            )
        stride = max(1, round(positive_scalar(sample_period, "sample_period") / dt))
        refresh = max(1, round(positive_scalar(refresh_period, "refresh_period") / dt))
        decay = float(np.exp(-self.pe_forgetting * stride * self.dt))
        n = len(self.alphas)
        canon = np.array(sorted(range(n), key=lambda j: -self.alphas[j]), dtype=np.int64)
        self.Q = np.zeros((n, self.dim, self.dim))
        self.pe = np.zeros(n)
        self.score = np.full(n, np.nan)
        self.theta_ls = np.zeros(self.dim)
        self.metric = np.zeros((self.dim, self.dim))
        counters = np.zeros(12, dtype=np.int64)
        counters[[STRIDE, REFRESH, CRITERION, REFEREE]] = (
            stride, refresh, CRITERIA[self.criterion], canon[0],
        )  # fmt: skip
        settings = np.full(10, np.nan)
        settings[[DT, DECAY, DWELL]] = (self.dt, decay, self.dwell_time)
        settings[DECAY_SPARSE] = decay**PE_EVERY
        settings[HYSTERESIS] = self.hysteresis
        self._counters, self._settings = counters, settings
        self.record = new_selector_record(
            self.Q, np.zeros(self.dim), canon, self.pe, self.score,
            np.zeros((2, self.dim, self.dim)), self.theta_ls, self.metric, counters, settings,
        )  # fmt: skip
        selector_reset(self.record)

    @property
    def index(self) -> int:
        """Index (in ``alphas``) of the order in use."""
        return int(self._counters[INDEX])

    @property
    def alpha(self) -> float:
        """Order in use."""
        return self.alphas[self.index]

    @property
    def champion(self) -> int:
        """Index of the champion (``"contraction"``: the order that holds between challenges)."""
        return int(self._counters[CHAMPION])

    @property
    def sample_stride(self) -> int:
        """Control steps between two samples of the information matrices."""
        return int(self._counters[STRIDE])

    def reset(self) -> None:
        """Forget all data and go back to the largest order."""
        selector_reset(self.record)

    def update(self, t: float, W: FloatArray, y: FloatArray, theta: FloatArray) -> int:
        r"""Account for this sample and return the index of the order to use.

        Args:
            t: Time [s].
            W: Filtered regressors of every order ``(n_orders, nv, dim)``.
            y: Filtered torques of every order ``(n_orders, nv)`` [N m].
            theta: The estimate before this sample's update ``(dim,)``.
        """
        W = np.ascontiguousarray(W, dtype=float)
        y = np.ascontiguousarray(y, dtype=float)
        theta = np.ascontiguousarray(theta, dtype=float)
        return int(selector_update(self.record, float(t), W, y, theta))


__all__ = [
    "ABORT",
    "CRITERIA",
    "MAX_HOLDS",
    "OrderSelector",
    "SelectorRecord",
    "new_selector_record",
    "referee_distance",
    "selector_reset",
    "selector_update",
]
