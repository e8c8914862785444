"""The ``fracpin`` command line: one entry point, one module per sub-command.

Each sub-command module defines ``add_parser(subparsers)`` (registers its
parser, with examples in its epilog) and ``run(args) -> int``. Conventions
shared by every command: ``--help`` with examples, exit code 0 on success and
2 on bad arguments or input (a one-line error, no traceback unless
``--debug``), ``--quiet``, a progress bar on long work, outputs written where
``--out`` says and listed at the end.
"""

from __future__ import annotations

import os

# A command-line run owns its process: one BLAS thread, as small dense
# factorisations are far slower threaded on a loaded 2-core machine. Set before
# numpy is imported; a value the user exported wins.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import importlib
import sys
import traceback
import warnings
from collections.abc import Sequence
from typing import Any

from ..errors import FracpinError, FracpinWarning
from ..version import __version__

#: Sub-command name -> module (relative to this package).
COMMANDS: dict[str, str] = {
    "reproduce": "reproduce",
    "simulate": "simulate",
    "view": "view",
    "robots": "robots",
    "study": "study",
    "identify": "identify",
    "scenarios": "scenarios",
    "sweep": "sweep",
    "tune": "tune",
}

EXIT_OK = 0
EXIT_ERROR = 1
EXIT_USAGE = 2


def common_options() -> argparse.ArgumentParser:
    """Parent parser with the options every sub-command takes."""
    parent = argparse.ArgumentParser(add_help=False)
    parent.add_argument("--quiet", action="store_true", help="print nothing but errors")
    parent.add_argument("--debug", action="store_true", help="show the full traceback on errors")
    return parent


def build_parser() -> argparse.ArgumentParser:
    """Return the top-level parser with every sub-command registered."""
    parser = argparse.ArgumentParser(
        prog="fracpin",
        description="Fractional-order composite adaptive control of robot manipulators.",
        epilog="Run 'fracpin COMMAND --help' for the options and examples of a command.",
    )

    parser.add_argument("--version", action="version", version=f"fracpin {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    parent = common_options()
    for module_name in COMMANDS.values():
        module = importlib.import_module(f".{module_name}", __name__)
        module.add_parser(subparsers, parent)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``fracpin`` command line and return its exit code.

    Exit codes: 0 success; 2 bad arguments or input (a ``FracpinError``, or a
    file that cannot be read or written), one line on stderr; 1 an unexpected
    error (one line, the traceback with ``--debug``); 130 Ctrl-C (commands that
    produce results save what was done first, marked incomplete).
    """
    command = "fracpin"
    args: argparse.Namespace | None = None
    try:
        parser = build_parser()
        try:
            args = parser.parse_args(argv)
        except SystemExit as exc:  # argparse exits 2 on usage errors, 0 on --help
            return int(exc.code or 0)
        if args.command is None:
            parser.print_help()
            return EXIT_USAGE
        command = f"fracpin {args.command}"
        module = importlib.import_module(f".{COMMANDS[args.command]}", __name__)
        with warnings.catch_warnings():
            warnings.showwarning = _one_line_warnings(command)
            return int(module.run(args))
    except KeyboardInterrupt:
        print(f"{command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader of stdout went away (``fracpin robots | head``): not an error.
        # Point stdout at /dev/null so the interpreter's final flush stays quiet.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_OK
    except (FracpinError, OSError) as exc:
        _report(args, f"{command}: error: {_describe(exc)}")
        return EXIT_USAGE
    except Exception as exc:
        _report(
            args,
            f"{command}: internal error: {type(exc).__name__}: {exc}"
            " (please report it; --debug shows the traceback)",
        )
        return EXIT_ERROR


def _one_line_warnings(command: str) -> Any:
    """A ``warnings.showwarning`` printing each fracpin warning once, as one line on stderr.

    A command-line user gets ``fracpin simulate: warning: ...``, not Python's
    file, line number and source line; other warnings keep Python's format.
    """
    original = warnings.showwarning
    shown: set[str] = set()

    def show(
        message: Warning | str,
        category: type[Warning],
        filename: str,
        lineno: int,
        file: Any = None,
        line: str | None = None,
    ) -> None:
        if not issubclass(category, FracpinWarning):
            original(message, category, filename, lineno, file, line)
            return
        text = str(message)
        if text not in shown:
            shown.add(text)
            print(f"{command}: warning: {text}", file=sys.stderr)

    return show


def _describe(exc: BaseException) -> str:
    """The message of an error; for an ``OSError``, its reason and file."""
    if isinstance(exc, OSError) and not isinstance(exc, FracpinError) and exc.strerror:
        names = [name for name in (exc.filename, exc.filename2) if name is not None]
        return f"{exc.strerror}: {' -> '.join(map(str, names))}" if names else exc.strerror
    return str(exc)


def _report(args: argparse.Namespace | None, line: str) -> None:
    if args is not None and getattr(args, "debug", False):
        traceback.print_exc()
    print(line, file=sys.stderr)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
