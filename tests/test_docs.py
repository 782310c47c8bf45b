"""The documentation in `docs/` against the code: every key of `ronde.wire.Keys` and every
topic of `wire.TOPIC_TYPES` is in the key table of docs/wire.md with its message type,
every wire message type has a section there listing each of its fields, every field of a
report is in docs/runs.md, the examples of docs/files.md are read by the loaders the
commands use, and every citation of a docs page and section, in the code or in the docs,
names a page and a section heading that exist.

A key, message or field added to wire.py fails here until docs/wire.md documents it.
"""

from __future__ import annotations

import inspect
import re
from pathlib import Path

import msgspec
import pytest

from ronde import wire
from ronde.calibration import parse_calibration
from ronde.demo import DEMO_BUILDING
from ronde.missions.taskfile import parse_mission
from ronde.places.load import parse_network
from ronde.scenario import parse_scenario
from ronde.sim.script import parse_world
from ronde.supervisor.drivable import load_building

ROOT = Path(__file__).parent.parent
DOCS = ROOT / "docs"
WIRE = DOCS / "wire.md"
PREFIX = f"{wire.ROOT}/r1/"
HEADING = re.compile(r"^#{1,4} (\d+(?:\.\d+)*)\.? ", re.M)
# `docs/<page>.md` with an optional section, as the code cites them (across a line too)
CITATION = re.compile(r"docs/([A-Za-z0-9_-]+\.md)(?:\s+§(\d+(?:\.\d+)*))?")
# `[page.md](page.md) §N`, as the pages cite each other
CROSS = re.compile(r"\[([A-Za-z0-9_-]+\.md)\]\(\1\)\s+§(\d+(?:\.\d+)*)")
CITING = ("ronde", "tests", "bench", "scripts", "examples")
TEXT = {".py", ".clp", ".lark", ".md", ".sh", ".yaml", ".toml"}


def section(text: str, title: str) -> str:
    """The body of the section whose heading line is `title`, up to the next heading of
    its level or above."""
    start = text.index(f"\n{title}\n") + len(title) + 2
    level = title.split(" ")[0]
    pattern = rf"^#{{1,{len(level)}}} "
    ends = [m.start() for m in re.finditer(pattern, text[start:], re.M)]
    return text[start : start + ends[0]] if ends else text[start:]


def key_rows() -> dict[str, str]:
    """The rows of docs/wire.md's key table, by their key."""
    table = section(WIRE.read_text(encoding="utf-8"), "## 2. Every key")
    rows = {}
    for line in table.splitlines():
        found = re.match(r"\| `([^`]+)` \|", line)
        if found:
            rows[found.group(1)] = line
    return rows


def keys() -> dict[str, type[msgspec.Struct] | None]:
    """Every key of a robot's namespace without its `ronde/<robot>/` prefix, with the
    message type published on it (None for a queryable or a subscription scope), and the
    keys outside the robots' namespaces that wire.py names, whole."""
    found: dict[str, type[msgspec.Struct] | None] = {
        value: None
        for value in vars(wire).values()
        if isinstance(value, str) and value.startswith(f"{wire.ROOT}/")
    }
    for name, value in vars(wire.Keys("r1")).items():
        if name != "robot":
            assert value.startswith(PREFIX), (name, value)
            found[value.removeprefix(PREFIX)] = wire.topic_type(value)
    for name, method in inspect.getmembers(wire.Keys, inspect.isfunction):
        if not name.startswith("_"):  # a key of one node's: ack, batch
            key = method(wire.Keys("r1"), "NODE")
            found[key.removeprefix(PREFIX).replace("NODE", "<node>")] = wire.topic_type(key)
    return found


def message_types() -> list[type[msgspec.Struct]]:
    """Every Struct that wire.py defines, the messages and the parts they are made of."""
    return [
        kind
        for _, kind in inspect.getmembers(wire, inspect.isclass)
        if issubclass(kind, msgspec.Struct)
        and kind.__module__ == wire.__name__
        and kind is not wire.Message
    ]


@pytest.mark.parametrize("key", sorted(keys()))
def test_every_key_is_in_the_key_table_with_its_message_type(key: str) -> None:
    rows = key_rows()
    assert key in rows, f"docs/wire.md §2 has no row for `{key}`"
    kind = keys()[key]
    if kind is not None:
        assert f"`{kind.__name__}`" in rows[key], f"the row of `{key}` does not name {kind}"


@pytest.mark.parametrize("topic", sorted(wire.TOPIC_TYPES))
def test_every_topic_is_in_the_key_table_with_its_message_type(topic: str) -> None:
    rows = key_rows()
    assert topic in rows, f"docs/wire.md §2 has no row for `{topic}`"
    assert f"`{wire.TOPIC_TYPES[topic].__name__}`" in rows[topic]


def test_the_key_table_names_only_keys_that_exist() -> None:
    assert set(key_rows()) <= set(keys())


@pytest.mark.parametrize("kind", message_types(), ids=lambda kind: kind.__name__)
def test_every_field_of_every_message_type_is_in_its_section(kind: type[msgspec.Struct]) -> None:
    text = WIRE.read_text(encoding="utf-8")
    title = f"### `{kind.__name__}`"
    assert f"\n{title}\n" in text, f"docs/wire.md has no section {title}"
    body = section(text, title)
    names = [field.encode_name for field in msgspec.structs.fields(kind)]
    if issubclass(kind, wire.Message):
        names.insert(0, "v")
    missing = [name for name in names if f"\n| `{name}` |" not in body]
    assert not missing, f"{title} in docs/wire.md does not list {missing}"


def test_the_message_sections_are_of_types_that_exist() -> None:
    text = WIRE.read_text(encoding="utf-8")
    documented = set(re.findall(r"^### `(\w+)`$", section(text, "## 3. Messages"), re.M))
    assert documented == {kind.__name__ for kind in message_types()}


def test_the_wire_version_is_the_one_documented() -> None:
    assert f"`{wire.WIRE_VERSION}` (`WIRE_VERSION`)" in WIRE.read_text(encoding="utf-8")


def examples() -> dict[str, str]:
    """The examples of docs/files.md that the loaders must read, by kind."""
    text = (DOCS / "files.md").read_text(encoding="utf-8")
    found = re.findall(r"<!-- checked: (\w+) -->\n```\w*\n(.*?)```", text, re.S)
    return dict(found)


def test_the_examples_of_the_file_formats_are_read_by_their_loaders() -> None:
    found = examples()
    assert set(found) == {"places", "mission", "world", "scenario", "calibration"}
    file = str(DOCS / "files.md")
    network = parse_network(found["places"], file)
    mission = parse_mission(found["mission"], file, network)
    assert [task.id for task in mission.tasks] == ["t1", "t2", "t3"]
    world = parse_world(found["world"], file, load_building(DEMO_BUILDING))
    assert len(world.events) == 8
    scenario = parse_scenario(found["scenario"], file)
    assert scenario.seeds == (1, 2)
    assert parse_calibration(found["calibration"], file).version == 1


def headings(page: str) -> set[str]:
    return set(HEADING.findall((DOCS / page).read_text(encoding="utf-8")))


def cited() -> list[tuple[str, str, str]]:
    """(where, page, section) of every citation of a docs page, in the code and the docs."""
    files = [ROOT / "README.md", *DOCS.glob("*.md")]
    files += [path for folder in CITING for path in (ROOT / folder).rglob("*")]
    found = []
    for path in files:
        if path.suffix not in TEXT or path == Path(__file__) or not path.is_file():
            continue
        text = path.read_text(encoding="utf-8")
        where = str(path.relative_to(ROOT))
        found += [(where, page, number) for page, number in CITATION.findall(text)]
        if path.parent == DOCS:
            found += [(where, page, number) for page, number in CROSS.findall(text)]
    return found


def test_every_citation_names_a_page_and_a_section_that_exist() -> None:
    found = cited()
    assert len(found) >= 20
    wrong = []
    for where, page, number in found:
        if not (DOCS / page).is_file():
            wrong.append(f"{where}: no page docs/{page}")
        elif number and number not in headings(page):
            wrong.append(f"{where}: docs/{page} has no section {number}")
    assert not wrong, "\n".join(wrong)


def test_every_field_of_the_report_is_in_runs_md() -> None:
    from ronde.report import summary, verdicts
    from ronde.run import Estimate, RobotLog, RobotRun, RunResult, RunSpec

    file = str(DOCS / "files.md")
    found = examples()
    network = parse_network(found["places"], file)
    mission = parse_mission(found["mission"], file, network)
    robot = RobotRun("r1", "hall", mission, Path("round.mission"))
    spec = RunSpec(places=Path("lab.yaml"), network=network, robots=(robot,), out=Path("out"))
    log = RobotLog(
        truths=[wire.Truth(t=0.08, x=0.0, y=0.0, theta=0.0)],
        poses=[Estimate(t=0.08, x=0.01, y=0.0, theta=0.0)],
    )
    result = RunResult(spec, {"r1": log}, 1.0, {"sim": 0}, "finished")
    report = summary(result, verdicts(result))
    body = section((DOCS / "runs.md").read_text(encoding="utf-8"), "## 2. report.json")
    rows = set(re.findall(r"^\| `(\w+)` \|", body, re.M))
    per_robot = report["robots"]["r1"]
    assert set(report) | set(per_robot) <= rows
    named = set(re.findall(r"`(\w+)`", body))
    assert set(per_robot["localization"]) | set(per_robot["tasks"][0]) <= named


def test_the_code_cites_the_docs_in_the_repository() -> None:
    """No citation of a design file outside the repository is left."""
    stale = [
        f"{path.relative_to(ROOT)}:{number}"
        for path in [ROOT / "README.md", *(p for f in CITING for p in (ROOT / f).rglob("*"))]
        if path.suffix in TEXT and path.is_file() and path != Path(__file__)
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if re.search(r"DESIGN\s*§", line)
    ]
    assert not stale, stale
