"""The report's contacts: every time the robot's body began touching something, counted
from the sim's collision events as a run's log holds them; the report made without
matplotlib in the run's process."""

from __future__ import annotations

import subprocess
import sys

import pytest
from test_sim_core import building, drive

from ronde.report import contacts
from ronde.robot import RobotConfig
from ronde.run import RobotLog
from ronde.sim.core import SimCore


def test_a_robot_driven_into_a_wall_twice_counts_two_contacts() -> None:
    core = SimCore(building(), RobotConfig(), (2.0, 1.0, 0.0), seed=2)
    outputs = drive(core, 1.0, 1.0, 60)  # into the east wall of the west room, pressing on
    outputs += drive(core, -0.5, -0.5, 10)  # back off
    outputs += drive(core, 0.5, 0.5, 40)  # and into it again
    log = RobotLog(sim_events=[e for out in outputs for e in out.events])
    found = contacts(log)
    assert found["count"] == 2
    assert [c["with"] for c in found["list"]] == ["wall", "wall"]
    first, second = found["list"]
    assert first["x"] == pytest.approx(4.98, abs=0.02) == second["x"]
    assert 2.0 < first["t"] < 4.8 < second["t"]


def test_a_robot_that_touches_nothing_has_no_contacts() -> None:
    core = SimCore(building(), RobotConfig(), (2.0, 3.0, 0.0), seed=2)
    outputs = drive(core, 0.3, 0.3, 30)
    log = RobotLog(sim_events=[e for out in outputs for e in out.events])
    assert contacts(log) == {"count": 0, "list": []}


@pytest.mark.processes
def test_the_run_process_imports_no_matplotlib() -> None:
    """A run's process reports without drawing (its drawing process draws run.png): its
    modules import matplotlib nowhere but where a picture is drawn."""
    modules = "ronde.cli, ronde.cli.run, ronde.cli.traffic, ronde.run, ronde.report, ronde.drawer"
    check = f"import sys, {modules}; print(sorted(m for m in sys.modules if 'matplotlib' in m))"
    done = subprocess.run([sys.executable, "-c", check], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout == "[]\n"
