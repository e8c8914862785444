"""numba's cache of fracpin's kernels: a notice before the first, slow compilation.

Every kernel is compiled by numba with ``cache=True``: on the first import
after an install (or after numba's cache was removed) compiling them all
takes about a minute, and later imports load them in seconds. Imported before
the first kernel (:mod:`~fracpin.fractional.modal_kernel` imports it), this
module compiles or loads a trivial probe kernel; a probe that had to be
compiled means an empty cache, and a :class:`~fracpin.errors.CompilationNotice`
says so before the minute of silence starts (the command line shows it as one
line, and not with ``--quiet``).
"""

from __future__ import annotations

import warnings

import numba

from ..errors import CompilationNotice

#: What the notice says.
COMPILING = (
    "compiling fracpin's numerical kernels for this installation (about a minute;"
    " numba caches them, so later runs start in seconds)"
)


@numba.njit("i8()", cache=True)
def _probe() -> int:
    """Nothing: whether numba compiled it or loaded it tells whether the cache is empty."""
    return 0


def cold() -> bool:
    """Whether numba compiled the probe in this process instead of loading it from its cache."""
    return bool(_probe.stats.cache_misses)


if cold():
    warnings.warn(COMPILING, CompilationNotice, stacklevel=2)
