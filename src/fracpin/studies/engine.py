"""Many closed-loop runs on Dask: a local cluster or an existing scheduler, one batch at a time.

:func:`open_engine` gives a :class:`Engine`: by default a
:class:`dask.distributed.LocalCluster` of ``workers`` processes with one
thread each (a closed-loop run is pure Python and NumPy on small arrays, so
processes, not threads, give the parallelism), or a client of an existing
scheduler (``tcp://host:port``, workers started with ``dask worker``).
:func:`run_batch` submits one task per experiment and reports each record as
it arrives, with a progress line; Ctrl-C cancels what is left and returns the
records already in.

What goes to a worker is the function :func:`~fracpin.studies.experiment_run.run_record`
(by reference: the worker imports the same fracpin) and the experiment as a
plain dictionary of its keys (strings, numbers, lists; about 1 kB); what
comes back is a :class:`~fracpin.studies.experiment_run.RunRecord` (a few
numbers and a status). Every worker builds its own robot, excitation and
controller, so results do not depend on which worker ran what.
"""

from __future__ import annotations

import contextlib
import logging
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from dask.distributed import Client, LocalCluster, as_completed

from ..errors import ParameterError
from .experiment_run import RunRecord, run_record

__all__ = ["Engine", "RunProgress", "open_engine", "run_batch"]


@dataclass
class Engine:
    """A connected Dask client and what it runs on.

    Attributes:
        client: The :class:`dask.distributed.Client`.
        workers: Number of worker processes (threads, for an external scheduler).
        kind: ``"local"`` (a cluster started here) or ``"scheduler"`` (an existing one).
        address: The scheduler's address.
    """

    client: Any
    workers: int
    kind: str
    address: str

    def describe(self) -> dict[str, Any]:
        """JSON-able description for summaries."""
        return {"engine": "dask.distributed", "kind": self.kind, "workers": self.workers}


@contextlib.contextmanager
def open_engine(
    workers: int | None = None, scheduler: str | None = None, timeout: float = 30.0
) -> Iterator[Engine]:
    """Start (or connect to) Dask for the duration of a ``with`` block.

    Args:
        workers: Worker processes of the local cluster (default 1); not with ``scheduler``.
        scheduler: Address of a running scheduler, e.g. ``tcp://127.0.0.1:8786``.
        timeout: How long to try to reach the scheduler [s].

    Raises:
        ParameterError: Both given, ``workers`` < 1, a malformed address or a
            scheduler that cannot be reached within ``timeout``.
    """
    if scheduler is not None and workers is not None:
        raise ParameterError(
            "give workers or a scheduler address, not both",
            name="scheduler",
            value=scheduler,
            expected="--workers N | --scheduler tcp://HOST:PORT",
        )
    if scheduler is None:
        count = 1 if workers is None else workers
        if isinstance(count, bool) or not isinstance(count, int) or count < 1:
            raise ParameterError(
                f"workers must be an integer >= 1, got {workers!r}",
                name="workers",
                value=workers,
                expected=">= 1",
            )
        with (
            LocalCluster(
                n_workers=count,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,  # no dashboard; its HTTP routes on a free local port
                scheduler_kwargs={"dashboard_address": "127.0.0.1:0"},
                silence_logs=logging.CRITICAL,  # no worker tracebacks when it closes
            ) as cluster,
            Client(cluster) as client,
        ):
            yield Engine(client, count, "local", str(cluster.scheduler_address))
        return
    if not isinstance(scheduler, str) or "://" not in scheduler:
        raise ParameterError(
            f"scheduler must be an address such as tcp://127.0.0.1:8786, got {scheduler!r}",
            name="scheduler",
            value=scheduler,
            expected="tcp://HOST:PORT",
        )
    try:
        client = Client(scheduler, timeout=timeout)
    except (OSError, TimeoutError) as exc:
        raise ParameterError(
            f"cannot reach the Dask scheduler at {scheduler}: {exc}",
            name="scheduler",
            value=scheduler,
            expected="a running 'dask scheduler' address",
        ) from exc
    with client:
        threads = sum(client.nthreads().values())
        if threads == 0:
            client.wait_for_workers(1, timeout=60)
            threads = sum(client.nthreads().values())
        yield Engine(client, threads, "scheduler", scheduler)


class RunProgress:
    """One progress line on stderr over runs: fraction done, failures, elapsed time.

    Args:
        total: Number of runs of the batch.
        show: Whether to draw the line (``None``: when stderr is a terminal).
        label: What the runs are (``"runs"``, ``"trials"``).
    """

    def __init__(self, total: int, show: bool | None, label: str = "runs") -> None:
        self.total = total
        self.show = sys.stderr.isatty() if show is None else bool(show)
        self.label = label
        self.done = 0
        self.failed = 0
        self.start = time.perf_counter()

    def update(self, record: RunRecord) -> None:
        """Count ``record`` and redraw the line."""
        self.done += 1
        self.failed += record.status != "ok"
        if not self.show:
            return
        fraction = self.done / max(self.total, 1)
        filled = int(30 * fraction)
        failed = f", {self.failed} failed" if self.failed else ""
        elapsed = time.perf_counter() - self.start
        sys.stderr.write(
            f"\r[{'#' * filled}{'.' * (30 - filled)}] {self.label} {self.done}/{self.total}"
            f"{failed}  elapsed {elapsed:.0f} s "
        )
        sys.stderr.flush()

    def close(self) -> None:
        """End the line."""
        if self.show and self.done:
            sys.stderr.write("\n")
            sys.stderr.flush()


def run_batch(
    engine: Engine,
    payloads: Sequence[dict[str, Any]],
    on_record: Callable[[int, RunRecord], None],
    progress: RunProgress | None = None,
) -> bool:
    """Run one experiment per payload on the engine, reporting records as they arrive.

    Args:
        engine: From :func:`open_engine`.
        payloads: Experiments as dictionaries (:meth:`ExperimentConfig.to_dict`).
        on_record: Called with (index in ``payloads``, record) for every finished run,
            in completion order; a task that the engine itself lost (a worker that
            died) comes back as a record with an ``error`` status.
        progress: Progress line to update.

    Returns:
        True if every run finished, False if Ctrl-C stopped the batch (the
        records already reported are kept; the others are cancelled).
    """
    futures = [engine.client.submit(run_record, payload, pure=False) for payload in payloads]
    index = {future.key: i for i, future in enumerate(futures)}
    try:
        for future in as_completed(futures):
            try:
                record = future.result()
            except Exception as exc:  # the task was lost (worker died, cancelled): a failed row
                record = RunRecord.failure(f"{type(exc).__name__}: {exc}", wall_s=float("nan"))
            on_record(index[future.key], record)
            if progress is not None:
                progress.update(record)
    except KeyboardInterrupt:
        engine.client.cancel(futures)
        return False
    return True
