"""Regenerate (or check) the README's generated number blocks.

Every number in ``README.md`` comes from a command. A generated block reads::

    <!-- numbers: <shell command, run from the repository root> -->
    ...the command's standard output, verbatim...
    <!-- /numbers -->

``python tools/readme_numbers.py`` runs each block's command from the
repository root (with the directory of the running Python first on ``PATH``,
so ``python`` and ``fracpin`` are the project's environment) and rewrites the
block with its output; ``--check`` changes nothing, prints a unified diff of
what differs and exits with 1. ``--only PATTERN`` keeps the blocks whose
command contains ``PATTERN``; ``--timeout`` bounds each command. A command
that fails, times out or prints nothing is an error naming that command
(exit 2). Timings are not reproducible: never put them in a block.

Run:  make readme-numbers          # rewrite README.md
      make readme-numbers-check    # exit 1 and show a diff if README.md is stale
"""

from __future__ import annotations

import argparse
import difflib
import os
import re
import signal
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OPEN = re.compile(r"^<!-- numbers: (?P<command>.+?) -->[ \t]*$")
CLOSE = re.compile(r"^<!-- /numbers -->[ \t]*$")
MARKER = re.compile(r"<!--\s*/?\s*numbers\b")
DEFAULT_TIMEOUT = 600.0
"""Seconds a block's command may run (the convention asks for about 60 s)."""


class BlockError(Exception):
    """A block is malformed, or its command failed: the message names it."""


@dataclass(frozen=True)
class Block:
    """One generated block of the README.

    Attributes:
        command: The shell command of the opening marker.
        line: 1-based line number of the opening marker.
        start: Index (0-based) of the first line inside the block.
        stop: Index of the closing marker's line.
    """

    command: str
    line: int
    start: int
    stop: int


def find_blocks(lines: list[str], source: str = "README.md") -> list[Block]:
    """Every ``numbers`` block of ``lines`` (the file split with ``keepends=True``).

    Raises:
        BlockError: An opening marker without its closing one, a closing
            marker without an opening one, a nested block, or a marker that
            looks like one but does not follow the convention.
    """
    blocks: list[Block] = []
    opened: tuple[str, int] | None = None
    fence: str | None = None  # outside blocks, markers inside a code fence are examples
    for index, raw in enumerate(lines):
        text = raw.rstrip("\r\n")
        if opened is None:
            stripped = text.lstrip()
            if fence is not None:
                if stripped.startswith(fence):
                    fence = None
                continue
            if stripped.startswith(("```", "~~~")):
                fence = stripped[:3]
                continue
        match = OPEN.match(text)
        if match:
            if opened is not None:
                raise BlockError(
                    f"{source}:{index + 1}: a numbers block opens inside the block of line"
                    f" {opened[1] + 1} ({opened[0]!r}); close that one with <!-- /numbers -->"
                )
            opened = (match.group("command").strip(), index)
        elif CLOSE.match(text):
            if opened is None:
                raise BlockError(
                    f"{source}:{index + 1}: <!-- /numbers --> closes no block;"
                    " open one with <!-- numbers: <command> -->"
                )
            command, begin = opened
            blocks.append(Block(command, begin + 1, begin + 1, index))
            opened = None
        elif MARKER.match(text.lstrip()):
            raise BlockError(
                f"{source}:{index + 1}: {text.strip()!r} looks like a numbers marker but is not"
                " '<!-- numbers: <command> -->' or '<!-- /numbers -->' on a line of its own"
            )
    if opened is not None:
        raise BlockError(
            f"{source}:{opened[1] + 1}: the block of {opened[0]!r} is never closed;"
            " add <!-- /numbers --> after its output"
        )
    return blocks


def environment() -> dict[str, str]:
    """The calling environment, with this Python's directory first on ``PATH``."""
    env = dict(os.environ)
    bindir = str(Path(sys.executable).parent)
    env["PATH"] = bindir + os.pathsep + env.get("PATH", "")
    env.setdefault("OPENBLAS_NUM_THREADS", "1")
    env.setdefault("OMP_NUM_THREADS", "1")
    env.setdefault("FRACPIN_NO_BROWSER", "1")
    return env


def run_block(block: Block, root: Path, timeout: float) -> str:
    """Run a block's command from ``root``; return its standard output.

    Raises:
        BlockError: The command timed out, exited with a non-zero status or
            printed nothing (the message names the command and its line).
    """
    where = f"README.md:{block.line}: {block.command!r}"
    process = subprocess.Popen(
        block.command,
        shell=True,
        cwd=root,
        env=environment(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group: a timeout stops all it started
    )
    try:
        stdout, stderr = process.communicate(timeout=timeout)
    except subprocess.TimeoutExpired as exc:
        os.killpg(process.pid, signal.SIGKILL)
        process.communicate()
        raise BlockError(
            f"{where} did not finish within {timeout:g} s (--timeout); a block's command should"
            " take about 60 s at most: use a shorter run"
        ) from exc
    except BaseException:  # Ctrl-C: stop the command and what it started, then stop
        os.killpg(process.pid, signal.SIGKILL)
        process.communicate()
        raise
    done = subprocess.CompletedProcess(block.command, process.returncode, stdout, stderr)
    if done.returncode != 0:
        tail = "\n".join(done.stderr.strip().splitlines()[-15:])
        raise BlockError(f"{where} exited with status {done.returncode}:\n{tail}")
    if not done.stdout.strip():
        raise BlockError(f"{where} printed nothing on standard output")
    return done.stdout if done.stdout.endswith("\n") else done.stdout + "\n"


def regenerate(
    text: str, root: Path, *, only: str | None, timeout: float, quiet: bool = False
) -> tuple[str, int]:
    """``text`` with the selected blocks rewritten; also how many blocks ran."""
    lines = text.splitlines(keepends=True)
    blocks = find_blocks(lines)
    chosen = [block for block in blocks if only is None or only in block.command]
    if only is not None and not chosen:
        listing = "; ".join(block.command for block in blocks) or "none"
        raise BlockError(f"no block's command contains {only!r} (blocks: {listing})")
    out = list(lines)
    for block in reversed(chosen):  # from the end: earlier indices stay valid
        if not quiet:
            print(f"running README.md:{block.line}: {block.command}", file=sys.stderr)
        output = run_block(block, root, timeout)
        out[block.start : block.stop] = output.splitlines(keepends=True)
    return "".join(out), len(chosen)


def write_atomic(path: Path, text: str) -> None:
    """Replace ``path`` by ``text`` atomically (never a half-written README)."""
    handle, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(handle, "w", encoding="utf-8", newline="") as stream:
            stream.write(text)
        os.replace(name, path)
    except BaseException:
        Path(name).unlink(missing_ok=True)
        raise


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point; returns the exit status (0, 1 when stale, 2 on errors)."""
    parser = argparse.ArgumentParser(
        description="Rewrite (or check) the README's <!-- numbers: <command> --> blocks.",
    )
    parser.add_argument("--check", action="store_true", help="change nothing; exit 1 if stale")
    parser.add_argument("--only", metavar="PATTERN", help="blocks whose command contains PATTERN")
    parser.add_argument(
        "--timeout",
        type=float,
        default=DEFAULT_TIMEOUT,
        help=f"seconds each command may run (default {DEFAULT_TIMEOUT:g})",
    )
    parser.add_argument("--list", action="store_true", help="list the blocks and exit")
    parser.add_argument("--readme", type=Path, default=ROOT / "README.md", help=argparse.SUPPRESS)
    parser.add_argument("--quiet", action="store_true", help="print only errors and diffs")
    args = parser.parse_args(argv)
    if not args.timeout > 0:
        parser.error(f"--timeout must be > 0 s, got {args.timeout:g}")
    readme: Path = args.readme
    try:
        text = readme.read_text(encoding="utf-8")
        if args.list:
            for block in find_blocks(text.splitlines(keepends=True)):
                print(f"README.md:{block.line}: {block.command}")
            return 0
        new, count = regenerate(
            text, readme.resolve().parent, only=args.only, timeout=args.timeout, quiet=args.quiet
        )
    except (BlockError, OSError) as exc:
        print(f"readme-numbers: error: {exc}", file=sys.stderr)
        return 2
    if new == text:
        if not args.quiet:
            print(f"readme-numbers: {count} block(s) up to date", file=sys.stderr)
        return 0
    if args.check:
        diff = difflib.unified_diff(
            text.splitlines(keepends=True),
            new.splitlines(keepends=True),
            fromfile="README.md",
            tofile="README.md (commands' output)",
        )
        sys.stdout.writelines(diff)
        print(
            "readme-numbers: README.md differs from its commands' output;"
            " run 'make readme-numbers' to rewrite it",
            file=sys.stderr,
        )
        return 1
    write_atomic(readme, new)
    if not args.quiet:
        print(f"readme-numbers: rewrote {count} block(s) of {readme}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
