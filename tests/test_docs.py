"""The project's documents cite only files that exist (no DESIGN.md the project lacks)."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CITED = re.compile(r"\b([A-Za-z0-9_./-]*[A-Z][A-Za-z0-9_-]*\.md)\b")


def test_every_cited_markdown_file_exists():
    """Each ``NAME.md`` named in src/, tests/, examples/ or the top-level .md files exists."""
    sources = [
        *ROOT.glob("src/**/*.py"),
        *ROOT.glob("tests/**/*.py"),
        *ROOT.glob("examples/*.py"),
        *ROOT.glob("*.md"),
    ]
    missing = []
    for path in sources:
        if path == Path(__file__):
            continue
        for name in CITED.findall(path.read_text(encoding="utf-8")):
            if not (ROOT / name).is_file() and not (path.parent / name).is_file():
                missing.append(f"{path.relative_to(ROOT)} cites {name}")
    assert missing == []
