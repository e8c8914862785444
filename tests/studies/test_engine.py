"""Tests for the Dask engine: argument checks and the progress line (runs: test_sweep)."""

from __future__ import annotations

import pytest

from fracpin.errors import ParameterError
from fracpin.studies.engine import RunProgress, open_engine
from fracpin.studies.experiment_run import RunRecord


def test_open_engine_refuses_bad_arguments() -> None:
    """Both workers and scheduler, workers < 1, a malformed or dead address: ParameterError."""
    with pytest.raises(ParameterError, match="not both"), open_engine(2, "tcp://127.0.0.1:1"):
        pass
    with pytest.raises(ParameterError, match="integer >= 1"), open_engine(0):
        pass
    with pytest.raises(ParameterError, match="tcp://"), open_engine(scheduler="127.0.0.1:1"):
        pass
    with (
        pytest.raises(
            ParameterError, match=r"cannot reach the Dask scheduler at tcp://127\.0\.0\.1:9"
        ),
        open_engine(scheduler="tcp://127.0.0.1:9", timeout=1.0),
    ):
        pass


def test_progress_counts_failures(capsys) -> None:
    """The progress line counts runs and failed runs, on stderr only when shown."""
    bar = RunProgress(3, show=True)
    bar.update(RunRecord(0.1, 0.1, 0.1, 1.0, "ok"))
    bar.update(RunRecord.failure("boom", 1.0))
    bar.close()
    err = capsys.readouterr().err
    assert "runs 2/3, 1 failed" in err
    quiet = RunProgress(1, show=False)
    quiet.update(RunRecord.failure("x", 0.0))
    assert quiet.failed == 1
    assert capsys.readouterr().err == ""
