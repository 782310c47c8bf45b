"""Loading place networks from YAML: what is accepted, and every refusal with where and what."""

from __future__ import annotations

from pathlib import Path

import pytest

from ronde.diagnostics import InvalidInput
from ronde.places.load import MAX_BYTES, load_network, parse_network
from ronde.places.model import Beacon, Door, Place, PlaceNetwork, Procedure, Route, Surveillance

PLACES = Path(__file__).parent / "data" / "places"


def errors(text: str) -> list[str]:
    """Every diagnostic for `text`, as `file:line:column: field: message`."""
    with pytest.raises(InvalidInput) as caught:
        parse_network(text, "b.yaml")
    return [str(diagnostic) for diagnostic in caught.value.diagnostics]


def file_errors(path: Path) -> list[str]:
    with pytest.raises(InvalidInput) as caught:
        load_network(path)
    return [str(diagnostic) for diagnostic in caught.value.diagnostics]


BASE = """\
name: t
places:
  hall: {x: 0, y: 0}
  door-a: {x: 6, y: 0}
routes:
  - {from: hall, to: door-a}
"""


def test_loads_every_field_of_a_full_network():
    network = load_network(PLACES / "office.yaml")
    assert network == PlaceNetwork(
        name="small-office",
        frame="office",
        places={
            "hall": Place(x=0.0, y=0.0),
            "door-a": Place(
                x=6.0, y=0.0, heading=90.0, radius=0.3, surveillance=[Surveillance.watch]
            ),
            "office-1": Place(x=6.0, y=4.0),
        },
        routes=[
            Route(
                from_="hall",
                to="door-a",
                procedure=Procedure.straight,
                speed=0.5,
                surveillance=[Surveillance.watch],
            ),
            Route(
                from_="door-a",
                to="office-1",
                procedure=Procedure.clothoid,
                speed=0.3,
                length=4.5,
            ),
        ],
        regions={"east-wing": ["door-a", "office-1"]},
        walls=[[(-1.0, -1.0), (8.0, -1.0)], [(-1.0, 1.0), (5.5, 1.0), (5.5, 5.0)]],
        doors={"d1": Door(segment=((5.5, 1.0), (6.5, 1.0)), open=True)},
        beacons={"b1": Beacon(x=7.5, y=4.5, sigma=0.05)},
    )


def test_fills_in_every_default():
    network = load_network(PLACES / "minimal.yaml")
    assert network.frame == "map"
    room = network.places["room"]
    assert (room.x, room.y, room.heading, room.radius, room.surveillance) == (
        1.0,
        2.0,
        None,
        0.5,
        [],
    )
    assert (network.routes, network.regions, network.walls) == ([], {}, [])
    assert (network.doors, network.beacons) == ({}, {})
    route = parse_network(BASE, "b.yaml").routes[0]
    assert route == Route(from_="hall", to="door-a")
    assert (route.procedure, route.speed, route.length, route.surveillance, route.oneway) == (
        Procedure.straight,
        0.4,
        None,
        [],
        False,
    )
    assert isinstance(network.places["room"].x, float)


def test_keeps_the_users_units_and_types():
    network = load_network(PLACES / "warehouse.yaml")
    assert network.places["bay"].heading == 180.0  # degrees, as written
    assert all(type(value) is float for p in network.places.values() for value in (p.x, p.y))
    assert [r.oneway for r in network.routes] == [True, True, True, True, False]
    assert network.beacons["pillar"] == Beacon(x=0.0, y=0.0, sigma=0.02)


def test_merge_keys_and_anchors_are_followed():
    network = load_network(PLACES / "anchors.yaml")
    assert [(r.from_, r.to, r.speed, r.procedure) for r in network.routes] == [
        ("a", "b", 0.2, Procedure.clothoid),
        ("b", "c", 0.2, Procedure.clothoid),
        ("c", "a", 0.4, Procedure.clothoid),
    ]


REFUSED = {
    "duplicate place": (
        "name: t\nplaces:\n  hall: {x: 0, y: 0}\n  hall: {x: 1, y: 0}\n",
        ["b.yaml:4:3: places.hall: duplicate key 'hall' (first given at line 3)"],
    ),
    "duplicate field": (
        BASE.replace("{x: 6, y: 0}", "{x: 6, y: 0, x: 7}"),
        ["b.yaml:4:24: places.door-a.x: duplicate key 'x' (first given at line 4)"],
    ),
    "duplicate key written differently": (
        "name: t\nplaces:\n  1: {x: 0, y: 0}\n  01: {x: 1, y: 0}\n",
        [
            "b.yaml:4:3: found duplicate key \"1\" with value \"{'x': 1, 'y': 0}\" (original"
            " value: \"{'x': 0, 'y': 0}\") (while constructing a mapping at line 3)"
        ],
    ),
    "route to an unknown place": (
        BASE.replace("to: door-a", "to: dor-a"),
        ["b.yaml:6:22: routes[0].to: route to unknown place 'dor-a' (did you mean 'door-a'?)"],
    ),
    "route from an unknown place": (
        BASE.replace("from: hall", "from: lobby"),
        ["b.yaml:6:12: routes[0].from: route from unknown place 'lobby'"],
    ),
    "self-loop": (
        BASE.replace("to: door-a", "to: hall") + "  - {from: door-a, to: hall}\n",
        ["b.yaml:6:22: routes[0].to: route from 'hall' leads back to itself"],
    ),
    "route given twice": (
        BASE + "  - {from: door-a, to: hall, oneway: true}\n",
        ["b.yaml:7:5: routes[1]: route door-a -> hall is already given by routes[0]"],
    ),
    "region naming an unknown place": (
        BASE + "regions:\n  west: [hall, dor-a]\n",
        [
            "b.yaml:8:16: regions.west[1]: region 'west' names unknown place 'dor-a'"
            " (did you mean 'door-a'?)"
        ],
    ),
    "zero speed": (
        BASE.replace("to: door-a}", "to: door-a, speed: 0}"),
        ["b.yaml:6:37: routes[0].speed: must be positive, got 0"],
    ),
    "negative length": (
        BASE.replace("to: door-a}", "to: door-a, length: -2.5}"),
        ["b.yaml:6:38: routes[0].length: must be positive, got -2.5"],
    ),
    "zero radius": (
        BASE.replace("{x: 6, y: 0}", "{x: 6, y: 0, radius: 0.0}"),
        ["b.yaml:4:32: places.door-a.radius: must be positive, got 0.0"],
    ),
    "negative beacon sigma": (
        BASE + "beacons:\n  b1: {x: 1, y: 1, sigma: -0.1}\n",
        ["b.yaml:8:27: beacons.b1.sigma: must be positive, got -0.1"],
    ),
    "text coordinate": (
        BASE.replace("x: 6", "x: six"),
        ["b.yaml:4:15: places.door-a.x: expected a number, got 'six'"],
    ),
    "boolean coordinate": (
        BASE.replace("x: 6", "x: true"),
        ["b.yaml:4:15: places.door-a.x: expected a number, got true"],
    ),
    "null coordinate": (
        BASE.replace("y: 0}\n  door", "y: null}\n  door"),
        ["b.yaml:3:19: places.hall.y: expected a number, got null"],
    ),
    "text heading": (
        BASE.replace("x: 6", "x: 6, heading: north"),
        ["b.yaml:4:27: places.door-a.heading: expected a number or null, got 'north'"],
    ),
    "NaN coordinate": (
        BASE.replace("x: 6", "x: .nan"),
        ["b.yaml:4:15: places.door-a.x: must be a finite number, got nan"],
    ),
    "infinite heading": (
        BASE.replace("y: 0}\n  door", "y: 0, heading: -.inf}\n  door"),
        ["b.yaml:3:31: places.hall.heading: must be a finite number, got -inf"],
    ),
    "point of three numbers": (
        BASE + "walls:\n  - [[0, 0], [1, 2, 3]]\n",
        ["b.yaml:8:14: walls[0][1]: expected a list of 2 items, got a list of 3"],
    ),
    "wall of one point": (
        BASE + "walls:\n  - [[0, 0], [5, 0]]\n  - [[0, 0]]\n",
        ["b.yaml:9:5: walls[1]: a wall needs at least two points, got 1"],
    ),
    "door of one point": (
        BASE + "doors:\n  d1: {segment: [[0, 0]]}\n",
        ["b.yaml:8:17: doors.d1.segment: expected a list of 2 items, got a list of 1"],
    ),
    "unknown procedure": (
        BASE.replace("to: door-a}", "to: door-a, procedure: follow_wall}"),
        [
            "b.yaml:6:41: routes[0].procedure: unknown procedure 'follow_wall' (did you mean"
            " 'follow-wall'?); allowed: straight, clothoid, follow-wall"
        ],
    ),
    "unknown surveillance": (
        BASE.replace("{x: 0, y: 0}", "{x: 0, y: 0, surveillance: [turn, patrol]}"),
        [
            "b.yaml:3:43: places.hall.surveillance[1]: unknown surveillance 'patrol';"
            " allowed: watch, turn"
        ],
    ),
    "unknown field in a route": (
        BASE.replace("to: door-a}", "to: door-a, sped: 1}"),
        [
            "b.yaml:6:30: routes[0].sped: unknown field 'sped' in a route (did you mean"
            " 'speed'?); allowed: from, to, procedure, speed, length, surveillance, oneway"
        ],
    ),
    "unknown top-level field": (
        BASE + "colour: blue\n",
        [
            "b.yaml:7:1: colour: unknown field 'colour' in a place network; allowed: name, frame,"
            " places, routes, regions, walls, doors, beacons"
        ],
    ),
    "the model's own spelling of from": (
        BASE.replace("from: hall", "from_: hall"),
        [
            "b.yaml:6:5: routes[0].from: missing required field 'from' of a route",
            "b.yaml:6:6: routes[0].from_: unknown field 'from_' in a route (did you mean"
            " 'from'?); allowed: from, to, procedure, speed, length, surveillance, oneway",
        ],
    ),
    "missing name": (
        BASE.replace("name: t\n", "frame: lab\n"),
        ["b.yaml:1:1: name: missing required field 'name' of a place network"],
    ),
    "missing places": (
        "name: t\n",
        ["b.yaml:1:1: places: missing required field 'places' of a place network"],
    ),
    "missing x": (
        BASE.replace("{x: 6, y: 0}", "{y: 0}"),
        ["b.yaml:4:11: places.door-a.x: missing required field 'x' of a place"],
    ),
    "no places": (
        "name: t\nplaces: {}\n",
        ["b.yaml:2:9: places: a building needs at least one place"],
    ),
    "places as a list": (
        "name: t\nplaces: [hall, door-a]\n",
        ["b.yaml:2:9: places: expected a mapping, got a list of 2"],
    ),
    "a place as a number": (
        "name: t\nplaces:\n  hall: 3\n",
        ["b.yaml:3:9: places.hall: expected a mapping for a place, got 3"],
    ),
    "a number as a place name": (
        BASE.replace("door-a: {x", "101: {x").replace("to: door-a", "to: '101'"),
        ["b.yaml:4:3: places.101: expected a name, got 101 (quote it: '101')"],
    ),
    "a number as the name": (
        BASE.replace("name: t", "name: 42"),
        ["b.yaml:1:7: name: expected text, got 42 (quote it: '42')"],
    ),
    "oneway not a boolean": (
        BASE.replace("to: door-a}", "to: door-a, oneway: yes}"),
        ["b.yaml:6:38: routes[0].oneway: expected true or false, got 'yes'"],
    ),
    "a custom tag": (
        BASE.replace("x: 6", "x: !metres 6"),
        ["b.yaml:4:15: places.door-a.x: expected a number, got a value tagged !metres"],
    ),
    "a date for a number": (
        BASE.replace("x: 6", "x: 2024-01-01"),
        ["b.yaml:4:15: places.door-a.x: expected a number, got date 2024-01-01"],
    ),
    "places cut off": (
        "name: t\nplaces:\n  hall: {x: 0, y: 0}\n  door-a: {x: 6, y: 0}\n  office: {x: 6, y: 4}\n"
        "  attic: {x: 0, y: 9}\n  cellar: {x: 0, y: -9}\n"
        "routes:\n  - {from: hall, to: door-a}\n  - {from: door-a, to: office, oneway: true}\n"
        "  - {from: attic, to: hall, oneway: true}\n",
        [
            "b.yaml:5:3: places.office: place 'office' has no way back to 'hall' by the routes",
            "b.yaml:6:3: places.attic: place 'attic' cannot be reached from 'hall' by the routes",
            "b.yaml:7:3: places.cellar: place 'cellar' cannot be reached from 'hall' nor lead"
            " back to it by the routes",
        ],
    ),
    "empty file": (
        "",
        ["b.yaml:1:1: empty file: expected a place network (a mapping with name and places)"],
    ),
    "only comments": (
        "# nothing yet\n\n",
        ["b.yaml:1:1: empty file: expected a place network (a mapping with name and places)"],
    ),
    "a list": (
        "# a list of places\n- hall\n- door-a\n",
        ["b.yaml:2:1: expected a mapping with name and places, got a list of 2"],
    ),
    "a scalar": (
        "\n\nhello\n",
        ["b.yaml:3:1: expected a mapping with name and places, got 'hello'"],
    ),
    "two documents": (
        BASE + "---\n" + BASE,
        [
            "b.yaml:7:1: but found another document (expected a single document in the stream"
            " at line 1)"
        ],
    ),
    "syntax error": (
        "name: t\nplaces: {hall: [1\n",
        [
            "b.yaml:3:1: expected ',' or ']', but got '<stream end>' (while parsing a flow"
            " sequence at line 2)"
        ],
    ),
    "a tab": (
        "name: t\n\tplaces: {}\n",
        [
            "b.yaml:2:1: a tab indents this line: YAML forbids tabs in indentation;"
            " indent with spaces"
        ],
    ),
    "a tab after a key": (
        "name: t\nplaces:\t{}\n",
        ["b.yaml:2:8: a tab: YAML forbids tabs here; use spaces"],
    ),
    "a key indented less than its block's": (
        "name: t\nplaces:\n  hall: {x: 0, y: 0}\n office: {x: 1, y: 0}\n",
        [
            "b.yaml:4:2: bad indent: 'office' (1 space) breaks the block of 'places' (line 2),"
            " whose keys are indented 2 spaces"
        ],
    ),
    "a key indented deeper than the one above": (
        "name: t\nplaces:\n  hall:\n    x: 0\n      y: 0\n",
        [
            "b.yaml:5:8: bad indent: 'y' (6 spaces) breaks the block of 'hall' (line 3): it is"
            " deeper than 'x' on line 4 (4 spaces), whose value is on that line"
        ],
    ),
    "an item indented less than its list's": (
        "name: t\nplaces: {a: {x: 0, y: 0}}\nwalls:\n  - [[0, 0], [1, 0]]\n - [[0, 1], [1, 1]]\n",
        [
            "b.yaml:5:2: bad indent: this list item (1 space) breaks the block of 'walls'"
            " (line 3), whose items are indented 2 spaces"
        ],
    ),
    "an unquoted ': ' in a value": (
        "name: lab: east\nplaces: {}\n",
        ["b.yaml:1:10: a ': ' inside a value: quote the value (\"...\") if it holds one"],
    ),
    "undefined alias": (
        "name: *n\nplaces: {}\n",
        ["b.yaml:1:7: found undefined alias 'n'"],
    ),
    "binary junk": (
        "name: t\nplaces:\x00\x01\x02",
        ["b.yaml:2:8: binary data: character U+0000 at byte offset 15 is not text"],
    ),
    "binary junk after wide characters": (
        "name: café\n\x07",
        ["b.yaml:2:1: binary data: character U+0007 at byte offset 12 is not text"],
    ),
}


@pytest.mark.parametrize(("text", "expected"), REFUSED.values(), ids=REFUSED.keys())
def test_refuses_with_where_and_what(text: str, expected: list[str]):
    assert errors(text) == expected


def test_reports_every_error_at_once():
    assert file_errors(PLACES / "many-errors.yaml") == [
        f"{PLACES / 'many-errors.yaml'}:{where}"
        for where in [
            "3:30: places.hall.radius: must be positive, got -1",
            "4:15: places.door-a.x: expected a number, got 'six'",
            "5:13: places.office-1.x: missing required field 'x' of a place",
            "7:22: routes[0].to: route to unknown place 'door-b' (did you mean 'door-a'?)",
            "8:22: routes[1].to: route from 'hall' leads back to itself",
            "9:41: routes[2].procedure: unknown procedure 'zigzag'; allowed: straight, clothoid,"
            " follow-wall",
            "9:56: routes[2].speed: must be positive, got 0",
            "11:23: regions.east-wing[1]: region 'east-wing' names unknown place 'ofice-1'"
            " (did you mean 'office-1'?)",
            "13:5: walls[0]: a wall needs at least two points, got 1",
            "14:1: colour: unknown field 'colour' in a place network; allowed: name, frame,"
            " places, routes, regions, walls, doors, beacons",
        ]
    ]


def test_reports_every_duplicate_key_at_once():
    text = "name: t\nplaces:\n  a: {x: 0, y: 0}\n  a: {x: 1, y: 0}\nname: u\n"
    assert errors(text) == [
        "b.yaml:4:3: places.a: duplicate key 'a' (first given at line 3)",
        "b.yaml:5:1: name: duplicate key 'name' (first given at line 1)",
    ]


def laughs(levels: int, fan_out: int) -> str:
    """The "billion laughs": each level a list of `fan_out` aliases of the level below."""
    lines = ["name: t", "places: {a: {x: 0, y: 0}}", "lol0: &lol0 [lol]"]
    for level in range(1, levels + 1):
        items = ", ".join([f"*lol{level - 1}"] * fan_out)
        lines.append(f"lol{level}: &lol{level} [{items}]")
    return "\n".join(lines) + "\n"


def test_refuses_an_alias_bomb_before_building_it():
    # 9 levels of 9 aliases: 81 aliases written, 9**9 (387 million) nodes once expanded, so
    # building or walking it would exhaust memory long before any test timeout
    assert errors(laughs(9, 9)) == ["b.yaml:7:49: aliases expand to more than 10000 nodes"]


def test_refuses_too_many_aliases():
    text = "name: t\nplaces: {a: {x: 0, y: 0}}\nn: &n 1\nmany: [" + ", ".join(["*n"] * 101) + "]\n"
    assert errors(text) == ["b.yaml:4:408: more than 100 aliases"]


def test_accepts_a_few_aliases():
    text = "name: &n t\nframe: *n\nplaces: {a: {x: 0, y: 0}}\n"
    assert parse_network(text, "b.yaml").frame == "t"


def test_refuses_a_recursive_alias():
    assert errors("name: t\nplaces: &p {a: *p}\n") == ["b.yaml:2:16: alias *p refers to itself"]


@pytest.mark.parametrize(
    ("text", "where"),
    [
        ("places: " + "[" * 100_000 + "]" * 100_000, "1:72"),
        ("a:\n" + "".join(" " * depth + "- \n" for depth in range(1000)), "65:64"),
    ],
    ids=["flow", "block"],
)
def test_refuses_deep_nesting(text: str, where: str):
    assert errors(text) == [f"b.yaml:{where}: nested deeper than 64 levels"]


def test_refuses_a_missing_file(tmp_path: Path):
    assert file_errors(tmp_path / "nowhere.yaml") == [f"{tmp_path / 'nowhere.yaml'}: no such file"]


def test_refuses_a_directory(tmp_path: Path):
    assert file_errors(tmp_path) == [f"{tmp_path}: cannot read: Is a directory"]


def test_refuses_a_file_that_is_not_utf8(tmp_path: Path):
    path = tmp_path / "latin1.yaml"
    path.write_bytes("name: t\nplaces:\n  café: {x: 0, y: 0}\n".encode("latin-1"))
    assert file_errors(path) == [f"{path}:3:6: not UTF-8 text: byte 0xe9 at byte offset 21"]


def test_refuses_binary_junk(tmp_path: Path):
    path = tmp_path / "map.png"
    path.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR")
    assert file_errors(path) == [f"{path}:1:1: not UTF-8 text: byte 0x89 at byte offset 0"]


def test_refuses_a_file_too_large(tmp_path: Path):
    path = tmp_path / "huge.yaml"
    path.write_text(BASE + "#" * MAX_BYTES)
    assert file_errors(path) == [f"{path}: file too large: more than 512 KiB"]
    with pytest.raises(InvalidInput, match="file too large"):
        parse_network(BASE + "#" * MAX_BYTES, "b.yaml")
