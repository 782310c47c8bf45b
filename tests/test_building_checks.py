"""What a building is checked for when it is loaded (its geometry, what the supervisor can
drive in it), on small buildings with one fault each and one with many: every message, its
file:line:column and the point named. Every command that loads a building refuses what
`ronde check` refuses, and every building ronde ships or flies in its tests passes."""

from __future__ import annotations

from pathlib import Path

import pytest

from ronde.demo import DEMO_BUILDING
from ronde.diagnostics import InvalidInput
from ronde.scenario import load_scenario
from ronde.supervisor.drivable import load_building

from helpers import DATA, SCENARIOS, run_ronde

GEOMETRY = DATA / "places" / "geometry"
CORRIDOR = "its corridor needs 0.50 m (half the robot's width and 0.10 m)"
FOLLOW_WALL = (
    "the supervisor drives straight and clothoid routes, not follow-wall: the robot would fail"
    " to take this route"
)

FAULTS = {
    "wall-crossed.yaml": [
        "8:5: routes[0]: route west -> east crosses the wall at line 11 at (5.00, 1.20) m",
    ],
    "jamb-grazed.yaml": [
        "8:5: routes[0]: route west -> east passes 0.30 m from the wall at line 11 at"
        f" (5.00, 2.20) m: {CORRIDOR}",
    ],
    "door-closed.yaml": [
        "7:5: routes[0]: route west -> east crosses the closed door lab-door at (5.00, 3.00) m",
    ],
    "corner-cut.yaml": [
        "10:5: routes[0]: the clothoid turn at corner, from south to west with the route at"
        f" line 11, passes 0.36 m from the wall at line 14 at (8.45, 4.45) m: {CORRIDOR}",
    ],
    "turn-too-tight.yaml": [
        "9:5: routes[0]: the clothoid turn at b, from a to c with the route at line 10, needs"
        " an angular acceleration of 877 deg/s^2 (the vehicle's limit: 360 deg/s^2): drawn at"
        " 0.23 of its size to fit in half the shorter route, it is too tight to drive",
    ],
    "place-on-wall.yaml": [
        "5:3: places.niche: place niche lies on the wall at line 10 at (5.00, 1.00) m",
        "7:5: routes[0]: route west -> niche crosses the wall at line 10 at (5.00, 1.00) m",
    ],
    "place-near-wall.yaml": [
        "6:3: places.nook: place nook is 0.30 m from the wall at line 10 at (0.00, 3.00) m,"
        " closer than half the robot's width (0.40 m)",
        "8:5: routes[0]: route centre -> nook passes 0.30 m from the wall at line 10 at"
        f" (0.00, 3.00) m: {CORRIDOR}",
    ],
    "door-narrow.yaml": [
        "12:3: doors.hatch: door hatch is 0.60 m wide, narrower than the robot (0.80 m)",
    ],
    "too-fast.yaml": [
        "7:28: routes[0].speed: speed 40 m/s is beyond the vehicle's limit of 1.5 m/s",
    ],
    "radius-too-large.yaml": [
        "4:22: places.west.radius: radius 50 m is larger than the room place west is in: the"
        " wall at line 9 is 2.00 m away at (0.00, 3.00) m",
    ],
    "follow-wall.yaml": [f"7:28: routes[0].procedure: {FOLLOW_WALL}"],
    "many-faults.yaml": [
        "10:5: places.hall.radius: radius 50 m is larger than the room place hall is in: the"
        " wall at line 30 is 1.00 m away at (9.00, 0.00) m",
        "14:3: places.alcove: place alcove is 0.20 m from the wall at line 33 at (0.00, 5.00) m,"
        " closer than half the robot's width (0.40 m)",
        "21:5: routes[0]: route entrance -> hall crosses the wall at line 35 at (5.00, 1.00) m",
        "23:5: routes[0].speed: speed 40 m/s is beyond the vehicle's limit of 1.5 m/s",
        "24:5: routes[1]: the clothoid turn at gallery, from hall to alcove with the route at"
        f" line 25, passes 0.36 m from the wall at line 36 at (8.45, 4.45) m: {CORRIDOR}",
        "25:5: routes[2]: route gallery -> alcove passes 0.20 m from the wall at line 33 at"
        f" (0.00, 5.00) m: {CORRIDOR}",
        "26:5: routes[3]: route alcove -> entrance passes 0.20 m from the wall at line 33 at"
        f" (0.00, 5.00) m: {CORRIDOR}",
        f"27:33: routes[4].procedure: {FOLLOW_WALL}",
        "28:5: routes[5]: route hall -> corner crosses the closed door service at (12.00, 3.40) m",
        "38:3: doors.gate: door gate is 0.50 m wide, narrower than the robot (0.80 m)",
    ],
}


def refusals(path: Path) -> list[str]:
    with pytest.raises(InvalidInput) as caught:
        load_building(path)
    return [str(diagnostic) for diagnostic in caught.value.diagnostics]


def test_every_fault_file_is_tested():
    assert sorted(FAULTS) == sorted(path.name for path in GEOMETRY.glob("*.yaml"))


@pytest.mark.parametrize("name", sorted(FAULTS))
def test_each_fault_is_refused_with_where_what_and_the_point(name: str):
    path = GEOMETRY / name
    assert refusals(path) == [f"{path}:{fault}" for fault in FAULTS[name]]


def test_the_buildings_ronde_ships_and_flies_pass():
    assert load_building(DEMO_BUILDING).name == "lifia-lab"
    assert load_building(DATA / "robot" / "arena.yaml").name == "arena"  # the robot tests'
    scenarios = [*sorted(SCENARIOS.glob("*.yaml")), SCENARIOS / "office" / "office.yaml"]
    for scenario in scenarios:
        assert load_scenario(scenario).network.places, scenario


@pytest.mark.processes
def test_check_prints_every_fault_on_stderr_and_exits_2():
    path = GEOMETRY / "many-faults.yaml"
    done = run_ronde("check", str(path))
    assert done.returncode == 2
    assert done.stdout == ""
    assert done.stderr.splitlines() == [f"error: {path}:{fault}" for fault in FAULTS[path.name]]


@pytest.mark.processes
def test_plan_run_and_scenario_refuse_what_check_refuses(tmp_path: Path):
    building = GEOMETRY / "wall-crossed.yaml"
    refused = f"error: {building}:{FAULTS[building.name][0]}\n"
    mission = tmp_path / "east.mission"
    mission.write_text("be at east during 00:01:00-00:02:00\n")
    scenario = tmp_path / "east.yaml"
    scenario.write_text(
        f"name: east\nplaces: {building}\nrobots:\n  - name: r1\n    start: west\n"
        f"    mission: be at east during 00:01:00-00:02:00\n    expect: {{t1: success}}\n"
    )
    out = tmp_path / "out"
    for command in (
        ["plan", str(mission), "--places", str(building)],
        ["run", str(mission), "--places", str(building), "--out", str(out)],
        ["scenario", str(scenario), "--out", str(out)],
    ):
        done = run_ronde(*command)
        assert (done.returncode, done.stdout, done.stderr) == (2, "", refused), command
    assert not out.exists()  # refused before anything ran
