"""`ronde plan` as a user runs it: the plan as a table, or exit 2 with every reason."""

from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from helpers import DATA, run_ronde

pytestmark = pytest.mark.processes

MISSIONS = DATA / "missions"


def ronde_plan(*args: str | Path) -> subprocess.CompletedProcess[str]:
    """`ronde plan ARGS` on a terminal wide enough for the table's rows not to wrap."""
    return run_ronde("plan", *args, columns=200)


def rows(stdout: str) -> list[list[str]]:
    """The cells of the table's body rows."""
    return [
        [cell.strip() for cell in line.strip("│").split("│")]
        for line in stdout.splitlines()
        if line.startswith("│")
    ]


def test_the_plan_of_a_feasible_mission() -> None:
    done = ronde_plan(MISSIONS / "patrol.mission", "--start", "corridor-1")
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""
    lines = done.stdout.splitlines()
    assert lines[0] == f"plan of {MISSIONS / 'patrol.mission'} in lifia-lab, from corridor-1"
    assert lines[1] == "  t1  be at robotics-door during 00:01:00-00:02:00"
    assert lines[2] == "  t2  survey east-wing during 00:02:00-00:08:00"
    table = rows(done.stdout)
    assert table[0] == [
        "1",
        "t1",
        "route",
        "corridor-1 → corridor-2 → robotics-door",
        "00:00:00",
        "00:00:31",
        "10.5 m",
    ]
    assert table[1] == ["2", "t3", "watch", "west-wing (6 places)", "00:00:00", "00:10:00", ""]
    assert table[-1] == ["21", "t4", "hold", "dock", "00:09:00", "00:10:00", ""]
    assert lines[-1] == "total: 68.8 m in 00:10:00"


def test_a_mission_on_the_demo_building_is_planned_from_its_dock(tmp_path: Path) -> None:
    mission = tmp_path / "dock.mission"
    mission.write_text("be at dock during +0s-+1s\n")  # from anywhere else: infeasible
    done = ronde_plan(mission)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[0] == f"plan of {mission} in lifia-lab, from dock"


def test_a_long_route_is_shown_by_its_ends() -> None:
    done = ronde_plan(MISSIONS / "patrol.mission", "--start", "corridor-4")
    assert done.returncode == 0, done.stderr
    assert rows(done.stdout)[0][:4] == [
        "1",
        "t1",
        "route",
        "corridor-4 → … → robotics-door (4 places)",
    ]


def test_an_infeasible_mission_exits_2_with_every_reason() -> None:
    mission = MISSIONS / "late.mission"
    done = ronde_plan(mission, "--start", "corridor-1")
    assert done.returncode == 2
    assert done.stdout == ""
    assert done.stderr.splitlines() == [
        f"infeasible: {mission}: t1 and t2 overlap: the robot cannot be at robotics-door"
        " during 00:00:10-00:02:00 and at dock during 00:01:00-00:03:00",
        f"infeasible: {mission}: t1: robotics-door cannot be reached before 00:00:10:"
        " earliest arrival 00:00:31",
        f"infeasible: {mission}: t2: dock cannot be reached before 00:01:00:"
        " earliest arrival 00:03:01",
        f"infeasible: {mission}: t3: east-wing cannot be surveyed by 00:04:00: the last"
        " visit, at lab-vision, ends at 00:05:33, 93 s late",
    ]


def test_a_bad_task_file_exits_2_naming_each_line() -> None:
    mission = MISSIONS / "typos.mission"
    done = ronde_plan(mission)
    assert done.returncode == 2
    assert "Traceback" not in done.stderr
    assert [line.split(": ", 1)[1].split(":")[:3] for line in done.stderr.splitlines()] == [
        [str(mission), str(line), str(column)]
        for line, column in [(2, 1), (3, 8), (4, 28), (5, 22), (6, 12)]
    ]


def test_unknown_names_exit_2_with_a_suggestion() -> None:
    mission = MISSIONS / "unknown.mission"
    done = ronde_plan(mission)
    assert done.returncode == 2
    assert done.stderr.splitlines() == [
        f"error: {mission}:1:7: unknown place 'dok' (did you mean 'dock'?)",
        f"error: {mission}:2:8: unknown region 'east-wng' (did you mean 'east-wing'?)",
        f"error: {mission}:3:24: unknown region 'robotics-door': it is a place",
    ]


def test_an_unknown_start_place() -> None:
    done = ronde_plan(MISSIONS / "patrol.mission", "--start", "dok")
    assert done.returncode == 2
    expected = "error: --start: unknown place 'dok' in lifia-lab (did you mean 'dock'?)\n"
    assert done.stderr == expected


def test_a_mission_on_another_building(tmp_path: Path) -> None:
    places = tmp_path / "hall.yaml"
    places.write_text(
        "name: hall\n"
        "places:\n"
        "  west: {x: 0, y: 0}\n"
        "  east: {x: 6, y: 0}\n"
        "routes:\n"
        "  - {from: west, to: east, speed: 0.3}\n"
    )
    mission = tmp_path / "m.mission"
    mission.write_text("be at east during +1m-+2m\n")
    done = ronde_plan(mission, "--places", places)
    assert done.returncode == 0, done.stderr
    # 6 m at 0.3 m/s accelerating at 0.3 m/s^2: 20 s + 1 s
    assert rows(done.stdout)[0] == [
        "1",
        "t1",
        "route",
        "west → east",
        "00:00:00",
        "00:00:21",
        "6.0 m",
    ]
    mission.write_text("be at west during +1m-+2m\n")
    assert ronde_plan(mission, "--places", places).returncode == 0
    broken = tmp_path / "broken.yaml"
    broken.write_text("name: hall\nplaces: {west: {x: 0}}\n")
    done = ronde_plan(mission, "--places", broken)
    assert done.returncode == 2
    assert done.stderr.startswith(f"error: {broken}:2:")


def test_a_missing_task_file(tmp_path: Path) -> None:
    done = ronde_plan(tmp_path / "none.mission")
    assert done.returncode == 2
    assert done.stderr == f"error: {tmp_path / 'none.mission'}: no such file\n"
