"""TESTING.md points only at tests that exist: every row names at least one collected test."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
TABLE = ROOT / "TESTING.md"
TEST_ID = re.compile(r"`(tests/[\w/]+\.py::[\w]+(?:\[[^\]`]+\])?)`")


def table_rows() -> list[tuple[str, list[str]]]:
    """(bad input, test ids) for every row of the tables in TESTING.md."""
    rows = []
    for line in TABLE.read_text(encoding="utf-8").splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if not line.startswith("|") or len(cells) < 3 or set(cells[0]) <= {"-"}:
            continue
        if cells[0] in ("bad input", "attack", "fault"):
            continue
        rows.append((cells[0], TEST_ID.findall(cells[-1])))
    return rows


@pytest.fixture(scope="module")
def collected() -> set[str]:
    """Node ids of the test files that TESTING.md names (pytest --collect-only)."""
    files = sorted({test.split("::")[0] for _, tests in table_rows() for test in tests})
    missing = [f for f in files if not (ROOT / f).is_file()]
    assert not missing, f"TESTING.md names files that do not exist: {missing}"
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider",
         "-m", "", *files],
        cwd=ROOT, capture_output=True, text=True, timeout=600, check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return {line.strip() for line in proc.stdout.splitlines() if "::" in line}


def exists(test: str, collected: set[str]) -> bool:
    """``file::name`` matches the function (any parameter); ``file::name[p]`` matches exactly."""
    return test in collected or any(node.startswith(test + "[") for node in collected)


def test_every_row_names_a_test() -> None:
    """Each row of every table in TESTING.md cites at least one test id."""
    rows = table_rows()
    assert len(rows) >= 40
    empty = [name for name, tests in rows if not tests]
    assert not empty, f"rows without a test: {empty}"


def test_every_named_test_exists(collected: set[str]) -> None:
    """Every test id cited in TESTING.md is collected by pytest (so it runs in the suite)."""
    cited = sorted({test for _, tests in table_rows() for test in tests})
    missing = [test for test in cited if not exists(test, collected)]
    assert not missing, f"TESTING.md cites tests that do not exist: {missing}"


def test_the_issue_list_is_covered() -> None:
    """Every bad input and fault of the hardening issue has its row (by keyword)."""
    text = TABLE.read_text(encoding="utf-8").lower()
    keywords = [
        "not xml", "truncated", "empty", "unknown joint type", "parent or child link", "cycle",
        "duplicate", "negative mass", "positive definite", "triangle inequality", "nan or inf",
        "floating or planar", "mimic", "mesh file that does not exist", "billion laughs",
        "quadratic blow-up", "local file", "url", "dtd", "wrong format version", "wrong arrays",
        "pickle", "wrong shapes", "gains not positive definite", "divergence",
        "ctrl-c during `simulate()`", "ctrl-c during `fracpin simulate`",
        "ctrl-c during `fracpin reproduce`", "ctrl-c during `fracpin robots",
        "ctrl-c during `fracpin view", "127.0.0.1", "unreachable", "determinism",
    ]  # fmt: skip
    missing = [k for k in keywords if k not in text]
    assert not missing, f"TESTING.md has no row for: {missing}"
