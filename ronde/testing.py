"""Flying a mission from a test (docs/files.md §5, docs/runs.md): the `fly` fixture, which
ronde's pytest plugin gives every test, and `Fly`, what it is.

    def test_the_robot_holds_at_the_dock(fly):
        flight = fly("be at dock during +0s-+10s")
        assert flight.success, flight
        assert flight.verdict("t1").numbers["max_distance"] < 0.1

`fly(mission, places=..., start=..., world=..., seed=..., rules=..., timeout=...)` flies the
mission as `ronde run` does (sim, vehicle, perception and supervisor as processes on
loopback zenoh) into a folder of the test's `tmp_path`, and returns its `Flight`: each
task's verdict and the report as report.json holds it. The mission is a task file's text or
the Path of one; `places` a place network's file (default: the demo building); `start` a
place (default: the demo's dock, else the building's first place); `world` a world script's
YAML text or the Path of one. A mission the planner refuses raises Infeasible with every
reason; a mistake in what is given raises InvalidInput naming where it is. A test that uses
`fly` is marked `processes`.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import pytest

from ronde.pytest_plugin import MARKER

if TYPE_CHECKING:
    from ronde.flight import Flight


class Fly:
    """Missions flown into numbered folders of `folder` (flight-1, flight-2, ...): what the
    `fly` fixture is, on the test's tmp_path."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.flights = itertools.count(1)

    def __call__(
        self,
        mission: str | Path,
        *,
        places: Path | None = None,
        start: str | None = None,
        world: str | Path | None = None,
        seed: int = 0,
        rules: Sequence[Path] = (),
        timeout: float | None = None,
    ) -> Flight:
        """Fly `mission` as robot r1, printing nothing; its Flight (see the module)."""
        from ronde import flight
        from ronde.demo import DEMO_BUILDING, default_start
        from ronde.diagnostics import InvalidInput
        from ronde.missions.taskfile import load_mission, parse_mission
        from ronde.run import RobotRun, RunSpec
        from ronde.sim.script import load_world, parse_world
        from ronde.supervisor.drivable import load_building
        from ronde.supervisor.rulebase import RuleBase

        out = self.folder / f"flight-{next(self.flights)}"
        out.mkdir(parents=True, exist_ok=True)
        building = (places or DEMO_BUILDING).resolve()
        network = load_building(building)  # its geometry checked, as every command does
        if isinstance(mission, Path):
            mission_file = mission.resolve()
            tasks = load_mission(mission_file, network)
        else:
            mission_file = (out / "r1.mission").resolve()
            mission_file.write_text(mission)
            tasks = parse_mission(mission, str(mission_file), network)
        world_file = None
        if isinstance(world, Path):
            world_file = world.resolve()
            load_world(world_file, network)
        elif world is not None:
            world_file = (out / "world.yaml").resolve()
            world_file.write_text(world)
            parse_world(world, str(world_file), network)
        start = start or default_start(building, network.places)
        if start not in network.places:
            raise InvalidInput.single(building, f"start: no place {start!r} in {network.name}")
        if rules:
            RuleBase(tuple(rules))  # a rule file CLIPS refuses, before a process starts
        spec = RunSpec(
            places=building,
            network=network,
            robots=(RobotRun("r1", start, tasks, mission_file),),
            out=out,
            seed=seed,
            rules=tuple(folder.resolve() for folder in rules),
            world=world_file,
            timeout=timeout,
        )
        return flight.fly(spec)


@pytest.fixture
def fly(tmp_path: Path) -> Fly:
    """Fly a mission and return its Flight (see the module's docstring)."""
    return Fly(tmp_path)


@pytest.hookimpl(tryfirst=True)  # before `-m` deselects by marker
def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Mark the tests that use `fly`: they start processes."""
    for item in items:
        if "fly" in getattr(item, "fixturenames", ()):
            item.add_marker(MARKER)
