"""Tests for the ``fracpin`` entry point's shared conventions (fracpin.cli)."""

from __future__ import annotations

import warnings

import pytest

from fracpin import cli
from fracpin.errors import FracpinWarning


def test_fracpin_warnings_are_one_line_and_shown_once(capsys: pytest.CaptureFixture[str]) -> None:
    """A fracpin warning (Ctrl-C, missing mesh...) prints once, as one line, no source line."""
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        warnings.showwarning = cli._one_line_warnings("fracpin simulate")
        for _ in range(3):  # e.g. the missing-mesh warning of visual, collision and a copy
            warnings.warn("simulation interrupted at t = 1 s", FracpinWarning, stacklevel=1)
        warnings.warn("something else", FracpinWarning, stacklevel=1)
    err = capsys.readouterr().err
    assert err.splitlines() == [
        "fracpin simulate: warning: simulation interrupted at t = 1 s",
        "fracpin simulate: warning: something else",
    ]
    assert "warnings.warn" not in err
    assert ".py:" not in err


def test_other_warnings_go_to_python_s_handler(capsys: pytest.CaptureFixture[str]) -> None:
    """A warning that is not fracpin's is passed on unchanged to the previous handler."""
    passed: list[tuple[str, type[Warning]]] = []
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        warnings.showwarning = lambda message, category, *rest: passed.append(
            (str(message), category)
        )
        warnings.showwarning = cli._one_line_warnings("fracpin view")
        warnings.warn("numpy says", RuntimeWarning, stacklevel=1)
    assert passed == [("numpy says", RuntimeWarning)]
    assert capsys.readouterr().err == ""
