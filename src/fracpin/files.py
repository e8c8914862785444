"""Files written whole or not at all, and values made JSON-able.

Every file fracpin writes (results, summaries, figures, HTML exports, JSON
listings) goes through :func:`atomic_write`: a temporary file in the same
folder, renamed over the destination once complete, so a crash or Ctrl-C never
leaves a half-written file. :func:`write_text` and :func:`write_json` are its
two common uses; :func:`to_jsonable` turns numpy values into JSON types.

Example:
    >>> write_json("summary.json", {"error": np.float64(0.01)})
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from .errors import ResultFileError

__all__ = ["atomic_write", "to_jsonable", "write_json", "write_text"]


def atomic_write(path: str | os.PathLike[str], write: Callable[[BinaryIO], object]) -> Path:
    """Write a file through ``write(handle)`` to a temporary name, then rename it.

    The temporary file lives in the destination folder (same file system, so
    :func:`os.replace` is atomic); on any error or Ctrl-C it is removed and
    the destination keeps its previous content. The file gets the usual
    permissions (``0o666`` minus the umask).

    Args:
        path: Destination file.
        write: Writes the content into the binary handle it is given.

    Returns:
        The destination path.

    Raises:
        ResultFileError: The folder does not exist or is not writable.
    """
    target = Path(path)
    try:
        fd, name = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    except OSError as exc:
        raise ResultFileError(
            f"cannot write {target}: {exc.strerror or exc}", path=str(target), reason="os"
        ) from exc
    tmp = Path(name)
    try:
        with os.fdopen(fd, "wb") as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, target)
    except BaseException as exc:
        tmp.unlink(missing_ok=True)
        if isinstance(exc, OSError):
            raise ResultFileError(
                f"cannot write {target}: {exc.strerror or exc}", path=str(target), reason="os"
            ) from exc
        raise
    return target


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def to_jsonable(value: Any) -> Any:
    """Convert numpy scalars/arrays (recursively) into JSON-able Python objects.

    Args:
        value: Any value; dicts, lists and tuples are converted item by item.

    Returns:
        ``value`` made of dicts, lists, strings, numbers, booleans and ``None``
        (non-finite floats and unknown objects as their ``repr``, paths as strings).
    """
    if isinstance(value, dict):
        return {str(key): to_jsonable(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [to_jsonable(item) for item in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return repr(value)  # JSON has no inf/nan
    if isinstance(value, str | int | float | bool) or value is None:
        return value
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    return repr(value)


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` (UTF-8, ending with a newline) atomically; return the path."""
    data = (text + ("" if text.endswith("\n") else "\n")).encode("utf-8")
    return atomic_write(path, lambda handle: handle.write(data))


def write_json(path: str | os.PathLike[str], value: Any, indent: int = 2) -> Path:
    """Write ``value`` as JSON (through :func:`to_jsonable`) atomically; return the path."""
    return write_text(path, json.dumps(to_jsonable(value), indent=indent))
