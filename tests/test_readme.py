"""The README: its table from the paper to the code names files and functions that exist, and
the scenario of a user's tests folder is collected as it says."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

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


MUSEUM = """\
name: museum
places:
  entrance: {x: 1, y: 2}
  gallery: {x: 5, y: 2}
  east-hall: {x: 9, y: 2}
  east-room: {x: 9, y: 6}
routes:
  - {from: entrance, to: gallery}
  - {from: gallery, to: east-hall}
  - {from: east-hall, to: east-room}
regions:
  east-wing: [east-hall, east-room]
doors:
  east-door: {segment: [[7, 1], [7, 3]], open: true}
"""


def test_the_scenario_of_a_users_tests_folder_is_collected_as_the_readme_says(
    pytester: pytest.Pytester,
) -> None:
    text = (ROOT / "README.md").read_text()
    example = text.split("with `tests/night-round.scenario.yaml`:\n\n```yaml\n")[1]
    pytester.makefile(".yaml", museum=MUSEUM)
    pytester.mkdir("tests")
    scenario = pytester.path / "tests" / "night-round.scenario.yaml"
    scenario.write_text(example.split("```")[0])
    done = pytester.runpytest("--collect-only", "-q")
    assert [line for line in done.outlines if "::" in line] == [
        f"tests/night-round.scenario.yaml::r1-{task}[seed{seed}]"
        for seed in (0, 1)
        for task in ("t1", "t2", "contacts")
    ]
