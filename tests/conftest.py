"""Fixtures (among them the simulator's first robots, calibrated), the `processes` marker
kept true, and the time a scenario test has: a test not marked `processes` that starts
Python or `ronde` as a process (in its own body or in a fixture it sets up) fails, so
`pytest -m "not processes"` starts none; the first test of a scenario's seed flies that
seed's whole run."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from ronde.calibrate import Measurement, calibrate
from ronde.launch import free_port
from ronde.pytest_plugin import ScenarioItem
from ronde.robot import RobotConfig

from helpers import CALIBRATED

pytest_plugins = ("pytester",)

PROGRAMS = {sys.executable, str(Path(sys.executable).with_name("ronde"))}
SCENARIO_TIMEOUT = 900  # s for a scenario's run on a loaded machine


@pytest.fixture
def hub() -> str:
    """A fresh loopback endpoint for one test's zenoh network."""
    return f"tcp/127.0.0.1:{free_port()}"


@pytest.fixture(scope="session")
def calibrations() -> dict[int, Measurement]:
    """Robots 0..9 calibrated by `ronde calibrate`'s own code for the odometry consistency
    test's 3 m square: 240 m straight and 20 turns, the noise rates covering what that leaves
    over the square's 12 m and one turn (5 % of the random slip's variance)."""
    robot = RobotConfig()
    return {
        seed: calibrate(robot, seed, distance=240.0, turns=20.0, horizon=12.0)
        for seed in CALIBRATED
    }


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        if isinstance(item, ScenarioItem):
            item.add_marker(pytest.mark.timeout(SCENARIO_TIMEOUT))


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None) -> Iterator[None]:
    """Run a test not marked `processes`, its fixtures' setup and teardown included, with
    Python and `ronde` refused as programs to start."""
    if item.get_closest_marker("processes") is not None:
        return (yield)
    start = subprocess.Popen._execute_child

    def refuse(self: subprocess.Popen, args: object, *rest: object) -> None:
        program = str(args[0] if isinstance(args, list | tuple) else args)
        if program in PROGRAMS:
            raise RuntimeError(f"{item.nodeid} starts {program}: mark it processes")
        start(self, args, *rest)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(subprocess.Popen, "_execute_child", refuse)
        return (yield)
