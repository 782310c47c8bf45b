"""Scenario files: every field read, every scenario of tests/scenarios sound, and every
refusal with file, line, column and field, inline missions' own mistakes among them."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

from ronde.demo import DEMO_BUILDING
from ronde.diagnostics import InvalidInput
from ronde.missions.planner import Infeasible, plan_mission
from ronde.missions.taskfile import Task, TaskKind, Window
from ronde.places.graph import build_graph
from ronde.scenario import RobotSpec, Verdict, load_scenario, parse_scenario
from ronde.sim.script import Box, BoxEvent, DoorEvent, Intruder, IntruderEvent, WorldScript

from helpers import DATA, SCENARIOS

OFFICE = SCENARIOS / "office"  # scenarios of the small office, read but not flown
FILE = OFFICE / "s.yaml"  # where the texts below are, for the files they name


def errors(text: str) -> list[str]:
    """Every diagnostic for the scenario `text`, as printed, paths from tests/scenarios/office."""
    with pytest.raises(InvalidInput) as caught:
        parse_scenario(textwrap.dedent(text), str(FILE))
    return [str(d).replace(f"{OFFICE}/", "") for d in caught.value.diagnostics]


def test_loads_every_field_of_a_scenario():
    path = OFFICE / "office.yaml"
    scenario = load_scenario(path)
    assert (scenario.name, scenario.file) == ("office round", str(path))
    assert scenario.places == (DATA / "places" / "office.yaml").resolve()
    assert scenario.network.name == "small-office"
    assert scenario.seeds == (3, 4)
    assert scenario.timeout == 300.0
    assert scenario.expect_infeasible is False
    assert scenario.world == WorldScript(
        events=(
            DoorEvent(at=10.0, door="d1", open=False),
            BoxEvent(at=20.0, box=Box(x=3.0, y=-0.5, width=0.4, height=0.4)),
            IntruderEvent(
                at=30.0,
                intruder=Intruder(
                    name="visitor", path=[(0.0, -0.5), (7.0, -0.5)], speed=1.0, radius=0.3
                ),
            ),
        )
    )
    r1, r2 = scenario.robots
    text = "be at door-a during 00:00:30-00:01:00"
    assert r1 == RobotSpec(
        name="r1",
        start="hall",
        mission=r1.mission,
        mission_text=text,
        expect={"t1": Verdict.failure},
    )
    assert r1.mission.file == str(path)
    assert r1.mission.tasks == (
        Task("t1", TaskKind.be_at, Window(30, 60), place="door-a", line=7, text=text),
    )
    mission_file = OFFICE / "office.mission"
    assert (r2.name, r2.start, r2.mission.file) == ("r2", "office-1", str(mission_file))
    assert r2.mission_text == mission_file.read_text()
    assert [(t.id, t.line) for t in r2.mission.tasks] == [("t1", 2), ("t2", 3)]
    assert r2.expect == {"t1": Verdict.success, "t2": Verdict.failure}  # unnamed: success
    assert (r1.contacts, r2.contacts) == (None, 0)


def test_a_short_scenario_takes_the_demo_building_one_seed_and_no_world():
    robots = "robots:\n  - {name: r1, start: dock, mission: be at dock during +1m-+2m}\n"
    scenario = parse_scenario("name: short\n" + robots, str(FILE))
    assert scenario.places == DEMO_BUILDING
    assert (scenario.seeds, scenario.world, scenario.timeout) == ((0,), WorldScript(), None)
    (robot,) = scenario.robots
    assert robot.expect == {"t1": Verdict.success}
    assert robot.mission.tasks[0].line == 3
    assert parse_scenario("name: short\nworld:\n" + robots, str(FILE)).world == WorldScript()


@pytest.mark.parametrize("path", sorted(SCENARIOS.glob("*.scenario.yaml")), ids=lambda p: p.name)
def test_every_scenario_to_run_loads_and_plans_as_it_expects(path: Path):
    scenario = load_scenario(path)
    graph = build_graph(scenario.network)
    refused = []
    for robot in scenario.robots:
        assert robot.expect or scenario.expect_infeasible
        try:
            plan_mission(robot.mission, scenario.network, graph, robot.start)
        except Infeasible:
            refused.append(robot.name)
    assert bool(refused) == scenario.expect_infeasible


def test_an_inline_mission_block_is_reported_line_for_line_in_the_scenario():
    assert errors(
        """\
        name: typos
        robots:
          - name: r1
            start: dock
            mission: |
              # the night round
              be at dok during 00:01:00-00:02:00

              survey east-wing durin 00:02:00-00:08:00
        """
    ) == [
        "s.yaml:7:13: robots[0].mission: unknown place 'dok' (did you mean 'dock'?)",
        "s.yaml:9:24: robots[0].mission: expected 'during', got 'durin' (did you mean 'during'?)",
    ]
    assert errors(
        """\
        name: typos
        robots:
          - name: r1
            start: dock
            mission: |
                be at dok during 00:01:00-00:02:00
                survey east-wng during 00:02:00-00:08:00
            expect: {t1: failure}
        """
    ) == [
        "s.yaml:6:15: robots[0].mission: unknown place 'dok' (did you mean 'dock'?)",
        "s.yaml:7:16: robots[0].mission: unknown region 'east-wng' (did you mean 'east-wing'?)",
    ]


def test_a_one_line_mission_is_reported_column_for_column():
    assert errors(
        """\
        name: typos
        robots:
          - {name: r1, start: dock, mission: be at dok during 00:01:00-00:02:00}
          - {name: r2, start: dock, mission: "be at dok during 00:01:00-00:02:00"}
          - {name: r3, start: dock, mission: 'be at dock during 00:03:00-00:02:00'}
        """
    ) == [
        "s.yaml:3:44: robots[0].mission: unknown place 'dok' (did you mean 'dock'?)",
        "s.yaml:4:45: robots[1].mission: unknown place 'dok' (did you mean 'dock'?)",
        "s.yaml:5:66: robots[2].mission: the window ends at 00:02:00, not after its start 00:03:00",
    ]


def test_a_mission_whose_lines_cannot_be_traced_is_reported_at_its_value():
    assert errors(
        """\
        name: folded
        robots:
          - name: r1
            start: dock
            mission: >
              be at dock during 00:01:00-00:02:00
              be at dock during 00:03:00-00:04:00
          - {name: r2, start: dock, mission: "be at dock during +1m-+2m\\nbe at dok during +2m-+3m"}
          - {name: r3, start: dock, mission: ""}
        """
    ) == [
        "s.yaml:5:14: robots[0].mission: mission line 1: expected the end of the task"
        " (one task per line), got 'be'",
        "s.yaml:8:38: robots[1].mission: mission line 2: unknown place 'dok'"
        " (did you mean 'dock'?)",
        "s.yaml:9:38: robots[2].mission: mission line 1: empty mission: expected at least"
        " one task, such as 'be at PLACE during 00:01:00-00:02:00'",
    ]


def test_every_mistake_in_a_scenario_file_is_reported_at_once():
    with pytest.raises(InvalidInput) as caught:
        load_scenario(OFFICE / "many-errors.yaml")
    assert [str(d).replace(f"{OFFICE}/", "") for d in caught.value.diagnostics] == [
        "many-errors.yaml:6:12: robots[0].start: unknown place 'hal' in small-office"
        " (did you mean 'hall'?)",
        "many-errors.yaml:9:24: robots[0].mission: expected 'during', got 'durin'"
        " (did you mean 'during'?)",
        "many-errors.yaml:10:11: robots[1].name: robot 'r1' is already given by robots[0]",
        "many-errors.yaml:13:13: robots[1].mission: unknown place 'office-2'"
        " (did you mean 'office-1'?)",
        "many-errors.yaml:14:14: robots[1].mission: unknown region 'west-wing'"
        " (did you mean 'east-wing'?)",
        "many-errors.yaml:15:18: robots[1].expect.t1: unknown verdict 'sucess'"
        " (did you mean 'success'?); allowed: success, failure",
        "many-errors.yaml:16:11: robots[2].name: robot name 'robot one':"
        " expected 1-32 letters, digits, '-' or '_'",
        "many-errors.yaml:18:19: robots[2].mission_file: no such mission file: nowhere.mission",
        "many-errors.yaml:19:8: seeds: give at least one seed (or leave seeds out for [0])",
        "many-errors.yaml:21:20: world[0].door: unknown door 'd2' in small-office"
        " (did you mean 'd1'?)",
        "many-errors.yaml:22:10: timeout: must be positive, got 0",
        "many-errors.yaml:23:1: colour: unknown field 'colour' in a scenario file;"
        " allowed: name, places, robots, seeds, world, timeout, expect_infeasible",
    ]


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        (
            "name: x\nrobots: []\n",
            ["s.yaml:2:9: robots: a scenario needs at least one robot"],
        ),
        (
            "robots: [{name: r1, start: dock, mission: be at dock during +1m-+2m}]\n",
            ["s.yaml:1:1: name: missing required field 'name' of a scenario file"],
        ),
        (
            "name: x\nrobots: [{name: r1, start: dok, mision: be at dock during +1m-+2m}]\n",
            [
                "s.yaml:2:10: robots[0]: a robot needs a mission (task-file text) or a"
                " mission_file",
                "s.yaml:2:28: robots[0].start: unknown place 'dok' in lifia-lab"
                " (did you mean 'dock'?)",
                "s.yaml:2:33: robots[0].mision: unknown field 'mision' in a robot entry"
                " (did you mean 'mission'?); allowed: name, start, mission, mission_file, expect,"
                " calibrated, localization, contacts",
            ],
        ),
        (
            "name: x\nrobots:\n  - name: r1\n    start: dock\n    mission: be at dock during"
            " +1m-+2m\n    mission_file: ../../data/missions/patrol.mission\n",
            [
                "s.yaml:6:5: robots[0].mission_file: give the mission inline or as mission_file,"
                " not both"
            ],
        ),
        (
            "name: x\nrobots:\n  - {name: r1, start: dock, mission: be at dock during +1m-+2m,"
            " expect: {t2: success, t1: done}}\n",
            [
                "s.yaml:3:74: robots[0].expect.t2: task 't2' is not in the mission,"
                " whose tasks are t1",
                "s.yaml:3:91: robots[0].expect.t1: unknown verdict 'done'; allowed: success,"
                " failure",
            ],
        ),
        (
            "name: x\nexpect_infeasible: true\nrobots:\n  - {name: r1, start: dock,"
            " mission: be at dock during +1m-+2m, expect: {t1: failure}}\n",
            [
                "s.yaml:4:73: robots[0].expect: no verdicts to expect: expect_infeasible says"
                " the planner refuses"
            ],
        ),
        (
            "name: x\nrobots:\n  - {name: r1, start: dock, mission: be at dock during +1m-+2m,"
            " contacts: -1}\n  - {name: r2, start: dock, mission: be at dock during +1m-+2m,"
            " contacts: none}\n",
            [
                "s.yaml:3:75: robots[0].contacts: must be 0 or more, got -1",
                "s.yaml:4:75: robots[1].contacts: expected a whole number or null, got 'none'",
            ],
        ),
        (
            "name: x\nseeds: [1, 2, 1, -1, 2.5, true]\nrobots:\n  - {name: r1, start: dock,"
            " mission: be at dock during +1m-+2m}\n",
            [
                "s.yaml:2:15: seeds[2]: seed 1 is already given by seeds[0]",
                "s.yaml:2:18: seeds[3]: a seed must not be negative, got -1",
                "s.yaml:2:22: seeds[4]: expected a whole number, got 2.5",
                "s.yaml:2:27: seeds[5]: expected a whole number, got true",
            ],
        ),
        (
            "name: x\nplaces: ../../data/places/nowhere.yaml\nrobots:\n  - {name: r1, start: dock,"
            " mission: be at dock during +1m-+2m}\n",
            ["s.yaml:2:9: places: no such place network: ../../data/places/nowhere.yaml"],
        ),
        (
            "name: x\nrobots:\n  - {name: r1, start: dock, mission: be at dock during +1m-+2m}\n"
            "world: {at: 5, door: d-vision, open: false}\n",
            ["s.yaml:4:8: world: expected a list of world events, got a mapping"],
        ),
        (
            "name: x\nrobots:\n  - {name: r1, start: dock, mission: be at dock during +1m-+2m}\n"
            "world:\n  - {at: 5, door: d-vison, open: false}\n  - {at: 6, box: {x: 1}}\n",
            [
                "s.yaml:5:19: world[0].door: unknown door 'd-vison' in lifia-lab"
                " (did you mean 'd-vision'?)",
                "s.yaml:6:18: world[1].box.height: missing required field 'height' of a box",
                "s.yaml:6:18: world[1].box.width: missing required field 'width' of a box",
                "s.yaml:6:18: world[1].box.y: missing required field 'y' of a box",
            ],
        ),
        (
            "name: x\ntimeout: soon\nexpect_infeasible: 1\nrobots:\n  - [r1, dock]\n",
            [
                "s.yaml:2:10: timeout: expected a number or null, got 'soon'",
                "s.yaml:3:20: expect_infeasible: expected true or false, got 1",
                "s.yaml:5:5: robots[0]: expected a mapping for a robot entry, got a list of 2",
            ],
        ),
    ],
)
def test_refusals_name_the_line_column_and_field(text: str, expected: list[str]):
    assert errors(text) == expected


def test_a_robot_may_be_calibrated_and_its_localization_bounded():
    robot = "  - {name: r1, start: dock, mission: be at dock during +1m-+2m, calibrated: true,\n"
    text = "name: x\nrobots:\n" + robot + "     localization: {rms: 0.05, max: 0.15}}\n"
    (r1,) = parse_scenario(text, str(FILE)).robots
    assert r1.calibrated and (r1.localization.rms, r1.localization.max) == (0.05, 0.15)
    wrong = text.replace("rms: 0.05", "rms: -1").replace("max: 0.15", "max: lots")
    found = errors(wrong)
    assert len(found) == 1 and "localization" in found[0] and "$.max" in found[0]
    assert any(
        "localization.rms: must be a positive m" in e for e in errors(text.replace("0.05", "0"))
    )


def test_mistakes_in_the_files_a_scenario_names_are_reported_in_those_files():
    places = "../../data/places/duplicate.yaml"
    found = errors(
        """\
        name: x
        places: ../../data/places/duplicate.yaml
        robots: [{name: r1, start: hall, mission: be at hall during +1m-+2m}]
        """
    )
    assert found == [f"{places}:4:3: places.hall: duplicate key 'hall' (first given at line 3)"]
    missions = "../../data/missions/unknown.mission"
    found = errors(
        """\
        name: x
        robots: [{name: r1, start: dock, mission_file: ../../data/missions/unknown.mission}]
        """
    )
    assert found == [
        f"{missions}:1:7: unknown place 'dok' (did you mean 'dock'?)",
        f"{missions}:2:8: unknown region 'east-wng' (did you mean 'east-wing'?)",
        f"{missions}:3:24: unknown region 'robotics-door': it is a place",
    ]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "s.yaml:1:1: empty file: expected a scenario (a mapping with name and robots)"),
        (
            "- name: x\n",
            "s.yaml:1:1: expected a scenario (a mapping with name and robots), got a list of 1",
        ),
        ("name: x\nname: y\n", "s.yaml:2:1: name: duplicate key 'name' (first given at line 1)"),
    ],
)
def test_files_that_are_no_scenario_are_refused(text: str, message: str):
    assert errors(text) == [message]


def test_a_missing_scenario_file_is_refused():
    with pytest.raises(InvalidInput, match="no such file"):
        load_scenario(OFFICE / "nowhere.yaml")
