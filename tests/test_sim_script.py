"""World scripts: what is accepted, every refusal with where and what, and the sim playing
doors and boxes at their times, the same way every run."""

from __future__ import annotations

import math

import msgspec
import pytest

from ronde.demo import DEMO_BUILDING
from ronde.diagnostics import InvalidInput
from ronde.places.load import load_network
from ronde.places.model import Door, Place, PlaceNetwork
from ronde.robot import RobotConfig
from ronde.sim.core import SimConfig, SimCore
from ronde.sim.drive import EXACT
from ronde.sim.script import (
    Box,
    BoxEvent,
    DoorEvent,
    Dropout,
    DropoutEvent,
    Intruder,
    IntruderEvent,
    Kidnap,
    KidnapEvent,
    KillEvent,
    Slip,
    SlipEvent,
    Stall,
    StallEvent,
    WorldScript,
    load_world,
    parse_world,
)

from helpers import DATA, run_ronde

WORLD = DATA / "world"
LAB = load_network(DEMO_BUILDING)
PERFECT = SimConfig(tolerances=EXACT, slip=0.0)  # nominal wheels that never slip
EXACT_ROBOT = RobotConfig(sonar_sigma=0.0, sonar_dropout=0.0)


def two_rooms() -> PlaceNetwork:
    """Two 5 x 6 m rooms side by side, an open 1.4 m door d1 in the wall between them."""
    return PlaceNetwork(
        name="two-rooms",
        places={"west": Place(x=2.0, y=3.0)},
        walls=[
            [(0, 0), (10, 0), (10, 6), (0, 6), (0, 0)],
            [(5, 0), (5, 2.3)],
            [(5, 3.7), (5, 6)],
        ],
        doors={"d1": Door(segment=((5, 2.3), (5, 3.7)), open=True)},
    )


def errors(text: str, network: PlaceNetwork = LAB) -> list[str]:
    """Every diagnostic for the world script `text`, as `file:line:column: field: message`."""
    with pytest.raises(InvalidInput) as caught:
        parse_world(text, "w.yaml", network)
    return [str(diagnostic) for diagnostic in caught.value.diagnostics]


def test_loads_doors_boxes_and_intruders_in_the_order_written():
    assert load_world(WORLD / "demo.yaml", LAB) == WorldScript(
        events=(
            DoorEvent(at=5.0, door="d-vision", open=False),
            BoxEvent(at=10.0, box=Box(x=22.5, y=3.0, width=0.6, height=0.6)),
            IntruderEvent(
                at=60.0,
                intruder=Intruder(
                    name="i1", path=[(22.0, 8.6), (29.0, 8.6)], speed=0.5, radius=0.25
                ),
            ),
            DoorEvent(at=90.0, door="d-vision", open=True),
        )
    )


@pytest.mark.parametrize(
    ("at", "seconds"),
    [
        ("12", 12.0),
        ("2.5", 2.5),
        ("0", 0.0),
        ("'00:01:30'", 90.0),
        ("01:00:00", 3600.0),
        ("+90s", 90.0),
        ("+1m30s", 90.0),
        ("+2h", 7200.0),
    ],
)
def test_at_is_seconds_a_clock_time_or_an_offset(at: str, seconds: float):
    (event,) = parse_world(f"- {{at: {at}, door: d-vision, open: false}}\n", "w", LAB).events
    assert event.at == seconds


def test_an_intruder_walks_at_a_default_speed_and_radius():
    text = "- {at: 1, intruder: {name: i1, path: [[0, 0], [1, 0]]}}\n"
    (event,) = parse_world(text, "w", LAB).events
    assert event.intruder == Intruder(name="i1", path=[(0.0, 0.0), (1.0, 0.0)])
    assert (event.intruder.speed, event.intruder.radius) == (0.8, 0.25)


def test_the_script_written_back_as_json_reads_the_same():
    script = load_world(WORLD / "demo.yaml", LAB)
    text = msgspec.json.encode(script.events).decode()
    assert parse_world(text, "again.json", LAB) == script


def test_every_mistake_is_reported_at_once_with_line_column_and_field():
    text = """\
- {at: -1, door: d-vison, open: false}
- {at: 1, box: {x: 5, y: 3, width: 0, height: 0.6}, door: d-vision}
- {at: "00:99:00", intruder: {name: i1, path: [[24, 8.3]], colour: red}}
- {at: soon, intruder: {name: i2, path: [[4, 8], [4, 8]], speed: -1}}
- {at: 3, dor: d-vision}
- 5
- {at: 3, box: {x: 1, y: 2, width: 1}}
- {at: 4, door: d-vision, open: maybe}
- {at: 4, box: {x: 1, y: 2, width: 1, height: 0}}
- {door: d-vision, open: true}
- {at: 2, intruder: {name: i3, path: [[1, 1], [2, 2]], radius: 0}}
- {at: .inf, door: d-vision, open: true}
- {at: true, door: d-vision, open: true}
- {at: 2, intruder: {name: i4, path: [[1, 1], [2, 2]]}}
- {at: 3, intruder: {name: i4, path: [[1, 1], [2, 2]]}}
- {at: 3, intruder: {name: i5, path: [[1, 1]]}}
"""
    assert errors(text) == [
        "w.yaml:1:8: [0].at: expected seconds from the start, 0 or more, got -1",
        "w.yaml:1:18: [0].door: unknown door 'd-vison' in lifia-lab (did you mean 'd-vision'?)",
        "w.yaml:2:11: [1].box: an event does one thing: give 'door' and 'box' as two events",
        "w.yaml:3:8: [2].at: minutes must be 00 to 59 in 00:99:00, got 99",
        "w.yaml:3:60: [2].intruder.colour: unknown field 'colour' in a intruder;"
        " allowed: name, path, speed, radius",
        "w.yaml:4:8: [3].at: expected seconds, a time like 00:01:30 or an offset like +90s,"
        " got 'soon'",
        "w.yaml:4:41: [3].intruder.path: the path has no length: its points coincide",
        "w.yaml:4:66: [3].intruder.speed: must be positive, got -1.0",
        "w.yaml:5:3: [4]: an event needs one of: door, box, intruder, kill, stall,"
        " sonar-dropout, slip, kidnap (did you mean 'door'?)",
        "w.yaml:6:3: [5]: expected a mapping for a world event, got 5",
        "w.yaml:7:16: [6].box.height: missing required field 'height' of a box",
        "w.yaml:8:33: [7].open: expected true or false, got 'maybe'",
        "w.yaml:9:47: [8].box.height: must be positive, got 0.0",
        "w.yaml:10:3: [9].at: missing required field 'at' of a door event",
        "w.yaml:11:64: [10].intruder.radius: must be positive, got 0.0",
        "w.yaml:12:8: [11].at: expected seconds from the start, 0 or more, got inf",
        "w.yaml:13:8: [12].at: expected seconds, a time like 00:01:30 or an offset like +90s,"
        " got true",
        "w.yaml:15:28: [14].intruder.name: intruder 'i4' is already given by [13]",
        "w.yaml:16:38: [15].intruder.path: a path needs two or more points, got 1",
    ]


def test_a_door_event_needs_a_door_the_building_has():
    no_doors = PlaceNetwork(name="hall", places={"a": Place(x=0, y=0)})
    assert errors("- {at: 1, door: d1, open: true}\n", no_doors) == [
        "w.yaml:1:17: [0].door: unknown door 'd1' in hall (it has no doors)"
    ]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("", "w.yaml:1:1: empty file: expected a list of world events"),
        ("# nothing yet\n", "w.yaml:1:1: empty file: expected a list of world events"),
        ("at: 5\ndoor: d1\n", "w.yaml:1:1: expected a list of world events, got a mapping"),
        ("- {at: 1, at: 2, door: d-vision, open: true}\n", "w.yaml:1:11: [0].at: duplicate key"),
        ("- {at: 1, door: [d-vision\n", "w.yaml:2:1: expected ',' or ']'"),
    ],
)
def test_files_that_are_no_list_of_events_are_refused(text: str, message: str):
    (found,) = errors(text)
    assert found.startswith(message)


def test_a_script_file_is_read_and_every_mistake_named_by_line():
    with pytest.raises(InvalidInput) as caught:
        load_world(WORLD / "bad.yaml", LAB)
    file = WORLD / "bad.yaml"
    assert [str(d) for d in caught.value.diagnostics] == [
        f"{file}:2:17: [0].door: unknown door 'd-vison' in lifia-lab (did you mean 'd-vision'?)",
        f"{file}:3:17: [1].box.height: missing required field 'height' of a box",
        f"{file}:4:39: [2].intruder.path: the path has no length: its points coincide",
    ]
    with pytest.raises(InvalidInput, match="no such file"):
        load_world(WORLD / "missing.yaml", LAB)


def sensor_0_ranges(outputs: list) -> list[float | None]:
    """The nose sonar's readings: sensor 0 fires every 24 x 60 ms."""
    return [r.range for out in outputs for r in out.sonar.ranges if r.sensor == 0]


def test_doors_and_boxes_change_at_their_times():
    core = SimCore(two_rooms(), EXACT_ROBOT, (2.0, 3.0, 0.0), config=PERFECT)
    script = """\
- {at: 1.0, door: d1, open: false}
- {at: "+2s", box: {x: 4.0, y: 3.0, width: 0.5, height: 0.5}}
- {at: 4.0, door: d1, open: true}
"""
    core.schedule(parse_world(script, "w", two_rooms()))
    outputs = [core.tick() for _ in range(60)]
    events = [(out.clock.tick, e.kind, e.t, e.detail) for out in outputs for e in out.events]
    box = {"x": 4.0, "y": 3.0, "width": 0.5, "height": 0.5}
    assert events == [
        (13, "door", pytest.approx(1.0), {"door": "d1", "open": False}),  # tick 13: 0.96-1.04 s
        (26, "box", pytest.approx(2.0), box),  # the step from 2.00 s is tick 26's first
        (51, "door", pytest.approx(4.0), {"door": "d1", "open": True}),
    ]
    # the nose sonar fires at 0.06, 1.50, 2.94 and 4.38 s: the far wall (beyond its 5 m),
    # the closed door, the box's near side, and the box still with the door open again
    assert sensor_0_ranges(outputs) == [
        None,
        pytest.approx(5.0 - 2.9),
        pytest.approx(3.75 - 2.9),
        pytest.approx(3.75 - 2.9),
    ]


def test_events_already_due_apply_at_the_next_step():
    core = SimCore(two_rooms(), EXACT_ROBOT, (2.0, 3.0, 0.0), config=PERFECT)
    for _ in range(5):
        core.tick()
    core.schedule(parse_world("- {at: 0.1, door: d1, open: false}\n", "w", two_rooms()))
    (event,) = core.tick().events
    assert (event.kind, event.t) == ("door", pytest.approx(0.4))


def test_scheduling_an_unknown_door_is_refused_before_the_run():
    core = SimCore(two_rooms(), RobotConfig(), (2.0, 3.0, 0.0))
    script = WorldScript(events=(DoorEvent(at=1.0, door="d2", open=False),))
    with pytest.raises(ValueError, match=r"unknown door 'd2' \(did you mean 'd1'\?\)"):
        core.schedule(script)


def test_the_same_seed_and_script_give_the_same_world_bit_for_bit():
    script = parse_world(
        """\
- {at: 0.5, box: {x: 3.6, y: 4.2, width: 0.4, height: 0.4}}
- {at: 1.0, door: d1, open: false}
- {at: 2.0, intruder: {name: i1, path: [[4.5, 0.8], [4.5, 5.2], [1.0, 5.2]], speed: 0.7}}
- {at: 12.0, door: d1, open: true}
""",
        "w",
        two_rooms(),
    )

    def run(seed: int, scripted: bool = True) -> tuple[list, list, list]:
        core = SimCore(two_rooms(), RobotConfig(), (2.0, 3.0, 0.0), seed=seed)
        if scripted:
            core.schedule(script)
        truths, sonar, events = [], [], []
        for k in range(250):
            core.set_motors(0.2 + 0.2 * math.sin(k / 20), 0.2 + 0.2 * math.cos(k / 15))
            out = core.tick()
            truths.append(out.truth)
            sonar.append(out.sonar)
            events.extend(out.events)
        return truths, sonar, events

    first = run(5)
    assert run(5) == first
    assert {e.kind for e in first[2]} >= {"box", "door", "intruder"}
    assert run(5, scripted=False)[1] != first[1]  # the script is heard by the sonars


@pytest.mark.processes
def test_ronde_sim_refuses_a_bad_world_script_naming_its_lines():
    result = run_ronde("sim", "--world", str(WORLD / "bad.yaml"), "--duration", "1")
    assert result.returncode == 2
    assert f"{WORLD / 'bad.yaml'}:2:17: [0].door: unknown door 'd-vison'" in result.stderr
    assert f"{WORLD / 'bad.yaml'}:3:17: [1].box.height: missing required field" in result.stderr
    assert "Traceback" not in result.stderr


def test_faults_are_events_of_the_script():
    text = """\
- {at: 40, kill: perception}
- {at: 60, stall: {node: supervisor, for: 3}}
- {at: 20, sonar-dropout: {for: 10, sensors: [0, 1, 2]}}
- {at: 21, sonar-dropout: {for: 1}}
- {at: 30, slip: {for: 5, factor: 0.5}}
- {at: 50, kidnap: {dx: 1.0, dtheta: 20}}
"""
    assert parse_world(text, "w", LAB).events == (
        KillEvent(at=40.0, kill="perception"),
        StallEvent(at=60.0, stall=Stall(node="supervisor", for_=3.0)),
        DropoutEvent(at=20.0, sonar_dropout=Dropout(for_=10.0, sensors=[0, 1, 2])),
        DropoutEvent(at=21.0, sonar_dropout=Dropout(for_=1.0)),
        SlipEvent(at=30.0, slip=Slip(for_=5.0, factor=0.5)),
        KidnapEvent(at=50.0, kidnap=Kidnap(dx=1.0, dy=0.0, dtheta=20.0)),
    )


def test_every_mistake_in_a_fault_is_reported_with_its_field_and_what_was_expected():
    text = """\
- {at: 1, kill: perceptoin}
- {at: 2, stall: {node: supervisor, for: 0}}
- {at: 3, sonar-dropout: {for: 2, sensors: [0, x]}}
- {at: 3, sonar-dropout: {for: 2, sensors: [0, 24]}}
- {at: 4, slip: {for: 2, factor: 1.5}}
- {at: 5, kidnap: {dx: 1, dz: 2}}
- {at: 6, slip: {factor: 0.5}}
- {at: 7, kidnap: {dx: .inf}}
- {at: 8, stall: {node: vehicle, for: 1}}
- {kill: supervisor}
- {at: 9, kill: supervisor, slip: {for: 1, factor: 0.5}}
"""
    assert errors(text) == [
        "w.yaml:1:17: [0].kill: expected a node: perception or supervisor, got 'perceptoin'"
        " (did you mean 'perception'?)",
        "w.yaml:2:42: [1].stall.for: must be positive, got 0.0",
        "w.yaml:3:48: [2].sonar-dropout.sensors[1]: expected `int`, got `str`",
        "w.yaml:4:48: [3].sonar-dropout.sensors[1]: expected a sonar of the ring, 0 to 23, got 24",
        "w.yaml:5:34: [4].slip.factor: expected a factor from 0 to 1, got 1.5",
        "w.yaml:6:27: [5].kidnap.dz: unknown field 'dz' in a kidnap (did you mean 'dy'?);"
        " allowed: dx, dy, dtheta",
        "w.yaml:7:17: [6].slip.for: missing required field 'for' of a slip",
        "w.yaml:8:24: [7].kidnap.dx: must be a finite number, got inf",
        "w.yaml:9:25: [8].stall.node: expected a node: perception or supervisor, got 'vehicle'",
        "w.yaml:10:3: [9].at: missing required field 'at' of a kill event",
        "w.yaml:11:29: [10].slip: an event does one thing: give 'kill' and 'slip' as two events",
    ]
