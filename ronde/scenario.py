"""Scenarios (docs/files.md §5): a building, robots with their start places, missions and the
verdict expected of each task, a scripted world and the seeds to run, in one YAML file:

    name: door closed on the route
    places: demo              # the bundled building, or a file relative to this one
    robots:
      - name: r1
        start: corridor-2
        mission: |            # the task file's text, or `mission_file: PATH`
          be at lab-vision during 00:04:00-00:05:00
        expect: {t1: success} # tasks not named are expected to succeed
        calibrated: false     # true: each seed's robot is calibrated (`ronde calibrate`'s
                              # own measurement) and its vehicle takes that calibration
        localization: {rms: 0.05, max: 0.15}  # optional: m the estimate may be off truth
        contacts: 0           # how many times its body touches anything (default: not judged)
    seeds: [1, 2]             # one run per seed (default [0])
    world:                    # the world script every robot's sim plays (sim.script)
      - {at: 5, door: d-vision, open: false}
    timeout: 600              # sim s after which a run stops (default: the run's own)
    expect_infeasible: false  # true: the planner must refuse the missions

Every mistake is reported at once with file, line, column and field; those in an inline
mission point at their line in the scenario file.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import Any

import msgspec
from ruamel.yaml.comments import CommentedMap, CommentedSeq
from ruamel.yaml.scalarstring import FoldedScalarString, LiteralScalarString

from ronde.demo import DEMO_BUILDING
from ronde.diagnostics import Diagnostic, InvalidInput, did_you_mean, read_input
from ronde.missions.taskfile import Mission, parse_mission
from ronde.places.model import PlaceNetwork
from ronde.sim.script import WorldScript, world_from_data
from ronde.supervisor.drivable import load_building
from ronde.wire import ROBOT_NAME
from ronde.yamlcheck import MAX_BYTES, FieldPath, Source, document, dotted, show

DEMO = "demo"  # `places:` naming the bundled building


class Verdict(StrEnum):
    """What a task's run must come to."""

    success = "success"
    failure = "failure"


class Bound(msgspec.Struct, frozen=True, kw_only=True, forbid_unknown_fields=True):
    """How far a robot's estimate may be from the truth over a run (m): the rms and the
    largest position error, as report.json gives them."""

    rms: float
    max: float


class RobotEntry(msgspec.Struct, frozen=True, kw_only=True, forbid_unknown_fields=True):
    """One robot as a scenario file gives it."""

    name: str
    start: str
    mission: str | None = None
    mission_file: str | None = None
    expect: dict[str, Verdict] = {}
    calibrated: bool = False
    localization: Bound | None = None
    contacts: int | None = None


class ScenarioFile(msgspec.Struct, frozen=True, kw_only=True, forbid_unknown_fields=True):
    """A scenario file's fields; robots, seeds and world are checked item by item."""

    name: str
    places: str = DEMO
    robots: list[Any]
    seeds: list[Any] = msgspec.field(default_factory=lambda: [0])
    world: Any = None  # a list of world events, or null for none
    timeout: float | None = None
    expect_infeasible: bool = False


@dataclass(frozen=True)
class RobotSpec:
    """A robot of a scenario, its mission parsed and checked against the building."""

    name: str
    start: str
    mission: Mission
    mission_text: str  # the task file's text, to hand to a supervisor
    expect: dict[str, Verdict]  # every task's verdict; empty when the planner must refuse
    calibrated: bool = False  # its vehicle takes the calibration of each seed's robot
    localization: Bound | None = None  # the estimate's error the run must stay within
    contacts: int | None = None  # how many contacts its run must count; None: not judged


@dataclass(frozen=True)
class Scenario:
    """A scenario file, validated: everything one `ronde scenario` needs."""

    name: str
    file: str
    places: Path  # the place network's file
    network: PlaceNetwork
    robots: tuple[RobotSpec, ...]
    seeds: tuple[int, ...]
    world: WorldScript
    timeout: float | None
    expect_infeasible: bool


def load_scenario(path: Path) -> Scenario:
    """Read and validate the scenario in the YAML file at `path`."""
    return parse_scenario(read_input(path, MAX_BYTES), str(path))


def parse_scenario(text: str, file: str) -> Scenario:
    """Validate the scenario written in `text`; `file` names it in diagnostics, and the
    places and mission files it names are found relative to it."""
    root = document(text, file, CommentedMap, "a scenario (a mapping with name and robots)")
    return _Reader(text, file, root).scenario()


@dataclass(frozen=True)
class _Inline:
    """Where an inline mission's text lies in the scenario file (1-based)."""

    line: int  # the value's line and column
    column: int
    first_line: int | None  # the file line of the text's first line, when lines map one to one
    indent: int = 0  # columns before the text on each of its lines

    def line_of(self, line: int) -> int:
        return self.line if self.first_line is None else self.first_line + line - 1

    def place(self, diagnostic: Diagnostic, file: str, field: str) -> Diagnostic:
        """A diagnostic of the mission text, moved to where that text is in the file."""
        if self.first_line is None or diagnostic.line is None:
            where = f"mission line {diagnostic.line}: " if diagnostic.line is not None else ""
            return Diagnostic(file, self.line, self.column, field, where + diagnostic.message)
        column = None if diagnostic.column is None else diagnostic.column + self.indent
        return Diagnostic(file, self.line_of(diagnostic.line), column, field, diagnostic.message)


class _Reader:
    """One scenario file being read: its positions, diagnostics and the building."""

    def __init__(self, text: str, file: str, document: CommentedMap) -> None:
        self.lines = text.split("\n")
        self.file = file
        self.base = Path(file).parent
        self.document = document
        self.source = Source(file)
        self.data: dict = self.source.plain(document, ())
        self.network: PlaceNetwork | None = None
        self.places: Path | None = None
        self.robots: list[RobotSpec] = []
        self.world = WorldScript()

    def scenario(self) -> Scenario:
        """The scenario, or InvalidInput with every mistake in it and the files it names."""
        self.source.check(self.data, ScenarioFile, ())
        self._network()
        self._robots()
        self._seeds()
        self._timeout()
        self._world()
        if self.source.diagnostics:
            raise InvalidInput(self.source.diagnostics)
        fields = msgspec.convert(self.data, ScenarioFile, strict=True)
        assert self.network is not None and self.places is not None  # else a diagnostic
        return Scenario(
            name=fields.name,
            file=self.file,
            places=self.places,
            network=self.network,
            robots=tuple(self.robots),
            seeds=tuple(fields.seeds),
            world=self.world,
            timeout=fields.timeout,
            expect_infeasible=fields.expect_infeasible,
        )

    def _network(self) -> None:
        """Load the building `places` names."""
        places = self.data.get("places", DEMO)
        if not isinstance(places, str):
            return
        path = DEMO_BUILDING if places == DEMO else self.base / places
        if not path.is_file():
            self.source.report(("places",), f"no such place network: {path}")
            return
        try:
            self.network = load_building(path)
        except InvalidInput as exc:
            self.source.diagnostics += exc.diagnostics
            return
        self.places = path.resolve()

    def _items(self, field: str, empty: str) -> list:
        """The items of a list field, reporting `empty` when it has none ([] when it is no
        list: the type check reports that)."""
        items = self.data.get(field)
        if not isinstance(items, list):
            return []
        if not items:
            self.source.report((field,), empty)
        return items

    def _robots(self) -> None:
        names: dict[str, int] = {}
        for index, robot in enumerate(self._items("robots", "a scenario needs at least one robot")):
            self._robot(index, robot, names)

    def _robot(self, index: int, robot: object, names: dict[str, int]) -> None:
        """Check one robot, every field that has the right type; keep it if all is well."""
        source, path = self.source, ("robots", index)
        fits = source.check(robot, RobotEntry, path)
        if not isinstance(robot, dict):
            return
        name, start = robot.get("name"), robot.get("start")
        if isinstance(name, str):
            if not ROBOT_NAME.match(name):
                source.report(
                    (*path, "name"),
                    f"robot name {name!r}: expected 1-32 letters, digits, '-' or '_'",
                )
            first = names.setdefault(name, index)
            if first != index:
                source.report(
                    (*path, "name"), f"robot {name!r} is already given by robots[{first}]"
                )
        network = self.network
        if isinstance(start, str) and network is not None and start not in network.places:
            source.report(
                (*path, "start"),
                f"unknown place {start!r} in {network.name}"
                f"{did_you_mean(start, list(network.places))}",
            )
        found = self._mission(index, robot)
        if found is None:
            return
        mission, text = found
        self._expect(index, robot.get("expect"), mission)
        contacts = robot.get("contacts")
        if isinstance(contacts, int) and contacts < 0:
            source.report((*path, "contacts"), f"must be 0 or more, got {contacts}")
            return
        if not fits:
            return
        entry = msgspec.convert(robot, RobotEntry, strict=True)
        expect = {task.id: entry.expect.get(task.id, Verdict.success) for task in mission.tasks}
        if self.data.get("expect_infeasible") is True:
            expect = {}
        if entry.localization is not None:
            for field in ("rms", "max"):
                value = getattr(entry.localization, field)
                if not (math.isfinite(value) and value > 0):
                    source.report(
                        (*path, "localization", field), f"must be a positive m, got {value!r}"
                    )
        self.robots.append(
            RobotSpec(
                entry.name,
                entry.start,
                mission,
                text,
                expect,
                entry.calibrated,
                entry.localization,
                entry.contacts,
            )
        )

    def _mission(self, index: int, robot: dict) -> tuple[Mission, str] | None:
        """The robot's mission, parsed and checked against the building, and its text."""
        path = ("robots", index)
        inline, named = robot.get("mission"), robot.get("mission_file")
        if "mission" in robot and "mission_file" in robot:
            self.source.report(
                (*path, "mission_file"),
                "give the mission inline or as mission_file, not both",
                key=True,
            )
            return None
        if "mission" not in robot and "mission_file" not in robot:
            self.source.report(path, "a robot needs a mission (task-file text) or a mission_file")
            return None
        if isinstance(named, str):
            file = self.base / named
            if not file.is_file():
                self.source.report((*path, "mission_file"), f"no such mission file: {file}")
                return None
            try:
                text = read_input(file, MAX_BYTES).removeprefix("\ufeff")
            except InvalidInput as exc:
                self.source.diagnostics += exc.diagnostics
                return None
            return self._checked(text, str(file), None, path)
        if isinstance(inline, str):
            return self._checked(inline, self.file, self._inline(index), path)
        return None

    def _checked(
        self, text: str, file: str, inline: _Inline | None, path: FieldPath
    ) -> tuple[Mission, str] | None:
        """Parse a mission and check it against the building; an inline one's diagnostics
        and task lines are moved to where its text is in the scenario file."""
        try:
            mission = parse_mission(text, file, self.network)
            if self.network is None:
                return None
        except InvalidInput as exc:
            found = exc.diagnostics
            if inline is not None:
                field = dotted((*path, "mission"))
                found = [inline.place(d, self.file, field) for d in found]
            self.source.diagnostics += found
            return None
        if inline is not None:
            tasks = [dataclasses.replace(t, line=inline.line_of(t.line)) for t in mission.tasks]
            mission = Mission(mission.file, tuple(tasks))
        return mission, text

    def _inline(self, index: int) -> _Inline:
        """Where robots[index].mission's text is: a literal block maps line for line, a
        one-line scalar column for column; anything else goes to the value's position."""
        node = self.document["robots"][index]
        value = node["mission"]
        line, column = node.lc.data["mission"][2:4]  # 0-based: the value, or its `|`
        at = _Inline(line + 1, column + 1, None)
        if isinstance(value, FoldedScalarString) or not value.strip():
            return at
        if isinstance(value, LiteralScalarString):
            body = self.lines[line + 1 :]
            first = next(text for text in body if text.strip())
            indent = len(first) - len(first.lstrip(" "))
            expected = value.split("\n")
            if all(b[indent:] == e for b, e in zip(body, expected, strict=False) if e):
                return _Inline(line + 1, column + 1, line + 2, indent)
            return at
        written = self.lines[line][column:]
        quote = written[:1] if written[:1] in ("'", '"') else ""
        if "\n" not in value and written[len(quote) :].startswith(value):
            return _Inline(line + 1, column + 1, line + 1, column + len(quote))
        return at

    def _expect(self, index: int, given: object, mission: Mission) -> None:
        """The expected verdicts name tasks of the mission, and there are verdicts to expect."""
        path = ("robots", index, "expect")
        if not isinstance(given, dict):
            return
        if given and self.data.get("expect_infeasible") is True:
            self.source.report(
                path, "no verdicts to expect: expect_infeasible says the planner refuses"
            )
        ids = [task.id for task in mission.tasks]
        for task in given:
            if task not in ids:
                self.source.report(
                    (*path, str(task)),
                    f"task {task!r} is not in the mission, whose tasks are {', '.join(ids)}",
                    key=True,
                )

    def _timeout(self) -> None:
        timeout = self.data.get("timeout")
        if isinstance(timeout, int | float) and not isinstance(timeout, bool) and timeout <= 0:
            self.source.report(("timeout",), f"must be positive, got {timeout!r}")

    def _world(self) -> None:
        """The world script, checked against the building."""
        world = self.document.get("world")
        if world is None:
            return
        if not isinstance(world, CommentedSeq):
            shown = show(self.data["world"])
            self.source.report(("world",), f"expected a list of world events, got {shown}")
        elif self.network is not None:
            try:
                self.world = world_from_data(world, self.file, self.network, ("world",))
            except InvalidInput as exc:
                self.source.diagnostics += exc.diagnostics

    def _seeds(self) -> None:
        seeds = self._items("seeds", "give at least one seed (or leave seeds out for [0])")
        seen: dict[int, int] = {}
        for index, seed in enumerate(seeds):
            if not isinstance(seed, int) or isinstance(seed, bool):
                self.source.report(("seeds", index), f"expected a whole number, got {show(seed)}")
                continue
            if seed < 0:
                self.source.report(("seeds", index), f"a seed must not be negative, got {seed}")
            first = seen.setdefault(seed, index)
            if first != index:
                self.source.report(
                    ("seeds", index), f"seed {seed} is already given by seeds[{first}]"
                )
