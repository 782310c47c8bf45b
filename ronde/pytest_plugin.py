"""Scenario files as pytest tests (docs/files.md §5), the plugin the package registers with pytest.

Every `*.scenario.yaml` pytest finds under its test paths is collected as one test per seed
and robot task, named `ROBOT-TASK[seedN]` (`r1-t2[seed0]`) under the file, so that `-k`
selects by file (`-k door-closed`), task (`-k "r1-t2"`) or seed (`-k seed1`); a robot
whose localization the file bounds has one more, `ROBOT-localization[seedN]`, and a robot
whose scenario expects a number of contacts one more, `ROBOT-contacts[seedN]`. A scenario
whose planner must refuse its missions is one test a seed, `infeasible[seedN]`. A test
fails when its task comes to anything but the verdict the file expects, saying both and
the verdict's detail; a scenario file with mistakes is a collection error naming each one's
file, line and field.

A scenario is flown once per seed, the first time one of its tests needs that seed; its
other tests of the seed read the verdicts of that run. The runs' files go to
`--ronde-out DIR/<the file's path from pytest's root folder, less .scenario.yaml>/seed-N`
(DIR by default `out/scenarios` in the root folder). The tests start real processes: they
are marked `processes`. The `fly` fixture of `ronde.testing` comes with the plugin.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pytest

if TYPE_CHECKING:
    from _pytest._code.code import TerminalRepr

    from ronde.flight import Outcome
    from ronde.run import RunSpec
    from ronde.scenario import Scenario

pytest_plugins = ("ronde.testing",)  # the `fly` fixture

SUFFIX = ".scenario.yaml"
MARKER = "processes"  # the marker of a test that starts processes
OUT = "out/scenarios"  # under pytest's root folder, unless --ronde-out says


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.getgroup("ronde").addoption(
        "--ronde-out",
        metavar="DIR",
        type=Path,
        help=f"Where the runs of scenario files leave their files (default: {OUT}).",
    )


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers", f"{MARKER}: starts ronde or Python processes (scenario runs, `fly`)"
    )


def pytest_collect_file(file_path: Path, parent: pytest.Collector) -> ScenarioFile | None:
    if file_path.name.endswith(SUFFIX):
        return ScenarioFile.from_parent(parent, path=file_path)
    return None


def pytest_terminal_summary(terminalreporter: pytest.TerminalReporter) -> None:
    """How many scenario runs flew, and where their files are."""
    config = terminalreporter.config
    flown = config.stash.get(_FLOWN, 0)
    if flown:
        terminalreporter.write_line(
            f"ronde: {flown} scenario run(s) flown, files in {_out(config)}"
        )


_FLOWN = pytest.StashKey[int]()  # scenario runs flown in this session


def _out(config: pytest.Config) -> Path:
    given = config.getoption("ronde_out")
    return given if given is not None else config.rootpath / OUT


@dataclass(frozen=True)
class _Seed:
    """What one seed of a scenario came to: every outcome by (robot, task), or the error
    that stopped its run."""

    outcomes: dict[tuple[str | None, str | None], Outcome]
    error: Exception | None = None


class ScenarioFile(pytest.File):
    """A scenario file: its tests, and each seed's run once it has flown."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.scenario: Scenario | None = None
        self.runs: dict[int, RunSpec] = {}
        self.seeds: dict[int, _Seed] = {}

    def collect(self) -> Iterator[ScenarioItem]:
        from ronde.diagnostics import InvalidInput
        from ronde.flight import CONTACTS
        from ronde.scenario import load_scenario

        try:
            self.scenario = load_scenario(self._shown(self.path))
        except InvalidInput as exc:
            raise self.CollectError(str(exc)) from None
        for seed in self.scenario.seeds:
            if self.scenario.expect_infeasible:
                yield ScenarioItem.from_parent(self, name=f"infeasible[seed{seed}]", seed=seed)
                continue
            for robot in self.scenario.robots:
                tasks = [task.id for task in robot.mission.tasks]
                if robot.localization is not None:
                    tasks.append("localization")
                if robot.contacts is not None:
                    tasks.append(CONTACTS)
                for task in tasks:
                    name = f"{robot.name}-{task}[seed{seed}]"
                    yield ScenarioItem.from_parent(
                        self, name=name, seed=seed, robot=robot.name, task=task
                    )

    def outcome(self, seed: int, robot: str | None, task: str | None) -> Outcome:
        """What `task` of `robot` came to on `seed`, flying the seed's run if none has."""
        if seed not in self.seeds:
            self.seeds[seed] = self._fly(seed)
        found = self.seeds[seed]
        if found.error is not None:
            raise found.error
        return found.outcomes[(robot, task)]

    def out(self, seed: int) -> Path:
        """The folder of the seed's run."""
        return self._specs()[seed].out

    def _specs(self) -> dict[int, RunSpec]:
        from ronde.flight import scenario_runs

        if not self.runs:
            assert self.scenario is not None  # collected
            root, path = self.config.rootpath, self.path
            where = path.relative_to(root) if path.is_relative_to(root) else Path(path.name)
            folder = where.parent / where.name.removesuffix(SUFFIX)
            self.runs = scenario_runs(self.scenario, _out(self.config) / folder)
        return self.runs

    def _fly(self, seed: int) -> _Seed:
        from ronde import flight

        assert self.scenario is not None  # collected
        spec = self._specs()[seed]
        try:
            outcomes = flight.planned(self.scenario, spec)
            if outcomes is None:
                self.config.stash[_FLOWN] = self.config.stash.get(_FLOWN, 0) + 1
                flown = flight.fly(spec)
                outcomes = flight.judged(self.scenario, seed, flown.verdicts, flown.report)
        except Exception as exc:
            return _Seed({}, exc)
        return _Seed({(o.robot, o.task): o for o in outcomes})

    def _shown(self, path: Path) -> Path:
        """The file as diagnostics name it: from where pytest was started, if it is below."""
        start = self.config.invocation_params.dir
        return path.relative_to(start) if path.is_relative_to(start) else path


class ScenarioItem(pytest.Item):
    """One task of a scenario on one seed (or, for a scenario expected infeasible, its
    missions): passes when it comes to the verdict the file expects."""

    parent: ScenarioFile

    def __init__(
        self, *, seed: int, robot: str | None = None, task: str | None = None, **kwargs: Any
    ) -> None:
        super().__init__(**kwargs)
        self.seed, self.robot, self.task = seed, robot, task
        self.add_marker(MARKER)

    def runtest(self) -> None:
        outcome = self.parent.outcome(self.seed, self.robot, self.task)
        if not outcome.as_expected:
            raise Mismatch(outcome, self._what(), self.parent.out(self.seed))

    def repr_failure(
        self, excinfo: pytest.ExceptionInfo[BaseException], style: Any = None
    ) -> str | TerminalRepr:
        if isinstance(excinfo.value, Mismatch):
            return str(excinfo.value)
        return super().repr_failure(excinfo, style)

    def reportinfo(self) -> tuple[Path, int | None, str]:
        line = self._line()
        where = (self.path, None) if line is None else (Path(line[0]), line[1] - 1)
        return (*where, f"{self._what()}, seed {self.seed}")

    def _what(self) -> str:
        """The task as a failure names it: robot, id and the task's own words."""
        if self.task is None:
            return "the missions, expected infeasible"
        line = self._line()
        text = f" ({line[2]})" if line is not None else ""
        return f"{self.robot} {self.task}{text}"

    def _line(self) -> tuple[str, int, str] | None:
        """The file and line of the task, and its text."""
        scenario = self.parent.scenario
        assert scenario is not None  # collected
        for robot in scenario.robots:
            for task in robot.mission.tasks:
                if (robot.name, task.id) == (self.robot, self.task):
                    return robot.mission.file, task.line, task.text.split("#", 1)[0].strip()
        return None


class Mismatch(Exception):
    """A task that came to another verdict than its scenario expects."""

    def __init__(self, outcome: Outcome, what: str, out: Path) -> None:
        super().__init__(outcome)
        self.outcome, self.what, self.out = outcome, what, out

    def __str__(self) -> str:
        o = self.outcome
        return (
            f"{self.what}, seed {o.seed}: expected {o.expected}, got {o.got}\n"
            f"  {o.detail}\n"
            f"  the run's files: {self.out}"
        )
