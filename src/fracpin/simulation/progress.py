"""The progress bar of one simulation on stderr (or a callback).

:class:`ProgressBar` reports one :func:`~fracpin.simulation.simulate` run; the
case study's line over all its runs is
:class:`~fracpin.studies.case_study.StudyProgressBar`.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable

ProgressArg = bool | None | Callable[[float], None]


class ProgressBar:
    """A minimal progress bar on stderr (or a callback), throttled to ~5 updates/s.

    Args:
        total: Number of steps of the run.
        progress: ``True`` for a bar on stderr, ``False`` for none, ``None``
            for a bar when stderr is a terminal, or a callback given the
            fraction done in [0, 1].
    """

    def __init__(self, total: int, progress: ProgressArg) -> None:
        self.total = total
        self.callback = progress if callable(progress) else None
        if progress is None:
            progress = sys.stderr.isatty()
        self.bar = bool(progress) and self.callback is None
        self.enabled = self.bar or self.callback is not None
        self.stride = max(1, total // 500)
        self.next = 0
        self.start = time.perf_counter()
        self.last = -1.0

    def update(self, k: int, t: float) -> None:
        """Report step ``k`` of ``total``, reached at simulated time ``t`` [s]."""
        self.next = k + self.stride
        fraction = k / self.total
        if self.callback is not None:
            self.callback(fraction)
            return
        now = time.perf_counter()
        if now - self.last < 0.2 and k < self.total:
            return
        self.last = now
        elapsed = now - self.start
        eta = elapsed * (1.0 - fraction) / fraction if fraction > 0 else float("nan")
        filled = int(30 * fraction)
        sys.stderr.write(
            f"\r[{'#' * filled}{'.' * (30 - filled)}] {100 * fraction:5.1f}%"
            f"  t = {t:.3f} s  elapsed {elapsed:.1f} s  eta {eta:.1f} s "
        )
        sys.stderr.flush()

    def close(self) -> None:
        """End the bar's line on stderr (nothing for a callback)."""
        if self.bar:
            sys.stderr.write("\n")
            sys.stderr.flush()


__all__ = ["ProgressArg", "ProgressBar"]
