"""Tests for the sub-command table (fracpin.cli.commands)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from fracpin import cli
from fracpin.cli.commands import COMMANDS, SUMMARIES, requested_command


def test_every_command_has_a_summary_and_a_module() -> None:
    """The two tables name the same commands, and each module registers its summary as help."""
    assert SUMMARIES.keys() == COMMANDS.keys()
    parser = cli.build_parser()
    (subparsers,) = [a for a in parser._actions if a.dest == "command"]
    helps = {choice.dest: choice.help for choice in subparsers._choices_actions}
    assert helps == SUMMARIES


@pytest.mark.parametrize(
    ("argv", "command"),
    [
        (["robots", "--json", "x.json"], "robots"),
        (["simulate", "--robot", "panda"], "simulate"),
        (["--help"], None),
        (["--version"], None),
        ([], None),
        (["simluate", "--robot", "panda"], None),
        (["-h", "sweep", "exp.toml"], "sweep"),
    ],
)
def test_requested_command_is_the_first_word_that_names_one(
    argv: list[str], command: str | None
) -> None:
    """The command is argv's first word that is not an option, if it names a command."""
    assert requested_command(argv) == command


def test_top_level_help_imports_no_command_module() -> None:
    """`fracpin --help`, `--version` and a typo load none of numpy, Pinocchio, numba, scipy."""
    code = (
        "import contextlib, io, sys; from fracpin import cli\n"
        "for argv in (['--help'], ['--version'], ['simluate']):\n"
        "    with contextlib.redirect_stdout(io.StringIO()):\n"
        "        with contextlib.redirect_stderr(io.StringIO()):\n"
        "            cli.main(argv)\n"
        "print(sorted(m for m in ('numpy', 'pinocchio', 'numba', 'scipy', 'fracpin.cli.robots')"
        " if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_lazy_parser_lists_the_same_commands_as_the_full_one(
    capsys: pytest.CaptureFixture[str],
) -> None:
    """`fracpin --help` from the lazy parser is the full parser's, word for word."""
    assert cli.main(["--help"]) == 0
    lazy = capsys.readouterr().out
    cli.build_parser().print_help()
    assert capsys.readouterr().out == lazy


def test_a_command_s_own_help_comes_from_its_module(capsys: pytest.CaptureFixture[str]) -> None:
    """`fracpin robots --help` shows the robots parser's description and examples."""
    assert cli.main(["robots", "--help"]) == 0
    out = capsys.readouterr().out
    assert "examples:" in out
    assert "--json" in out
