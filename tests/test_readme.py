"""The README's table from the paper to the code names files and functions that exist."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).parent.parent
SECTION = "### From the paper to the code"


def where_cells() -> list[str]:
    """The `where` cell of every row of the table."""
    text = (ROOT / "README.md").read_text()
    table = text[text.index(SECTION) :].split("\n\n")[1]
    rows = [line for line in table.splitlines() if line.startswith("| §")]
    return [row.strip("|").split("|")[2] for row in rows]


def defines(source: str, name: str) -> bool:
    """Whether a Python or CLIPS source defines `name` (a `Class.method` by its method)."""
    name = name.split(".")[-1]
    python = rf"^\s*(def|class) {re.escape(name)}\b"
    clips = rf"\((defrule|deffunction|deftemplate) \w+::{re.escape(name)}\b"
    return bool(re.search(python, source, re.M) or re.search(clips, source))


def test_every_file_and_function_the_table_names_exists() -> None:
    cells = where_cells()
    assert len(cells) >= 15
    checked = 0
    for cell in cells:
        source = file = ""
        for token in re.findall(r"`([^`]+)`", cell):
            if "*" in token:
                continue
            if "/" in token or token.endswith(".py"):
                path = ROOT / "ronde" / token
                assert path.is_file(), token
                source, file = path.read_text(), token
            else:
                assert defines(source, token), f"{file} does not define {token}"
                checked += 1
    assert checked >= 20
