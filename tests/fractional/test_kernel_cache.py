"""Tests for the notice before numba compiles the kernels (fracpin.fractional.kernel_cache)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from fracpin.fractional.kernel_cache import COMPILING

IMPORT = "import fracpin.fractional.modal_kernel"


def _import_with_cache(cache: Path) -> str:
    """Stderr of a fresh interpreter importing the first kernel with numba's cache in ``cache``."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    done = subprocess.run(
        [sys.executable, "-c", IMPORT], env=env, capture_output=True, text=True, check=True
    )
    return done.stderr


def test_an_empty_cache_gives_the_notice_once(tmp_path: Path) -> None:
    """The first import with an empty numba cache says it compiles; the next import is silent."""
    first = _import_with_cache(tmp_path)
    assert COMPILING in first
    assert "CompilationNotice" in first
    assert COMPILING not in _import_with_cache(tmp_path)
