"""The bundled demo building: what it holds, and that the robot fits everywhere it is sent."""

from __future__ import annotations

import itertools
import math

import msgspec
import networkx as nx

from ronde.demo import DEMO_BUILDING
from ronde.places.graph import build_graph
from ronde.places.load import load_network
from ronde.places.model import Door, Place, PlaceNetwork, Point, Procedure, Route
from ronde.robot import RobotConfig

ROBOT = RobotConfig()
# Half the body's width plus a margin: a route's centre line stays this far from walls.
ROUTE_CLEARANCE = 0.5
# The circle the body sweeps turning in place about its wheel axis (~0.98 m), rounded up.
PLACE_CLEARANCE = max(1.0, math.hypot(ROBOT.length - ROBOT.rear_overhang, ROBOT.width / 2))
CORRIDOR_WIDTH = 2.4
# Rooms are the places named office-* or lab-*.
ROOM_PREFIXES = ("office-", "lab-")

Segment = tuple[Point, Point]


NETWORK = load_network(DEMO_BUILDING)


def _sub(a: Point, b: Point) -> Point:
    return (a[0] - b[0], a[1] - b[1])


def _cross(u: Point, v: Point) -> float:
    return u[0] * v[1] - u[1] * v[0]


def point_segment_distance(p: Point, s: Segment) -> float:
    a, b = s
    ab, ap = _sub(b, a), _sub(p, a)
    length2 = ab[0] ** 2 + ab[1] ** 2
    t = 0.0 if length2 == 0 else max(0.0, min(1.0, (ap[0] * ab[0] + ap[1] * ab[1]) / length2))
    return math.hypot(a[0] + t * ab[0] - p[0], a[1] + t * ab[1] - p[1])


def segments_cross(s: Segment, r: Segment) -> bool:
    """Whether two segments share a point (touching counts)."""
    (a, b), (c, d) = s, r
    d1, d2 = _cross(_sub(b, a), _sub(c, a)), _cross(_sub(b, a), _sub(d, a))
    d3, d4 = _cross(_sub(d, c), _sub(a, c)), _cross(_sub(d, c), _sub(b, c))
    if ((d1 > 0 > d2) or (d1 < 0 < d2)) and ((d3 > 0 > d4) or (d3 < 0 < d4)):
        return True
    return min(point_segment_distance(p, q) for p, q in ((c, s), (d, s), (a, r), (b, r))) < 1e-12


def segment_distance(s: Segment, r: Segment) -> float:
    if segments_cross(s, r):
        return 0.0
    return min(
        point_segment_distance(s[0], r),
        point_segment_distance(s[1], r),
        point_segment_distance(r[0], s),
        point_segment_distance(r[1], s),
    )


def wall_segments(network: PlaceNetwork) -> list[Segment]:
    return [(w[i], w[i + 1]) for w in network.walls for i in range(len(w) - 1)]


def closed_door_segments(network: PlaceNetwork) -> list[Segment]:
    return [door.segment for door in network.doors.values() if not door.open]


def route_segment(network: PlaceNetwork, i: int) -> Segment:
    route = network.routes[i]
    a, b = network.places[route.from_], network.places[route.to]
    return (a.x, a.y), (b.x, b.y)


def polygon_area(ring: list[Point]) -> float:
    return abs(sum(_cross(ring[i], ring[i + 1]) for i in range(len(ring) - 1))) / 2


def inside(p: Point, ring: list[Point]) -> bool:
    """Even-odd rule on a closed ring (first point repeated last)."""
    hits = 0
    for (x0, y0), (x1, y1) in itertools.pairwise(ring):
        if (y0 > p[1]) != (y1 > p[1]) and p[0] < x0 + (p[1] - y0) * (x1 - x0) / (y1 - y0):
            hits += 1
    return hits % 2 == 1


def route_ids(network: PlaceNetwork) -> list[str]:
    return [f"{r.from_}->{r.to}" for r in network.routes]


def route_violations(network: PlaceNetwork, clearance: float = ROUTE_CLEARANCE) -> list[str]:
    """Routes closer than `clearance` to a wall (jambs included) or a closed door.

    An open door's segment may be crossed: it spans a gap in the walls.
    """
    obstacles = wall_segments(network) + closed_door_segments(network)
    return [
        f"{route_id} is {d:.2f} m from {obstacle}"
        for i, route_id in enumerate(route_ids(network))
        for obstacle in obstacles
        if (d := segment_distance(route_segment(network, i), obstacle)) < clearance
    ]


def place_violations(network: PlaceNetwork, clearance: float = PLACE_CLEARANCE) -> list[str]:
    """Places closer than `clearance` to a wall or a door, open or not (one may close while
    the robot turns beside it)."""
    obstacles = wall_segments(network) + [door.segment for door in network.doors.values()]
    return [
        f"{name} is {d:.2f} m from {obstacle}"
        for name, place in network.places.items()
        for obstacle in obstacles
        if (d := point_segment_distance((place.x, place.y), obstacle)) < clearance
    ]


def boundary_violations(network: PlaceNetwork) -> list[str]:
    """What lies outside the outer wall boundary, or that there is no closed boundary."""
    closed = [w for w in network.walls if len(w) >= 4 and w[0] == w[-1]]
    if not closed:
        return ["no wall polyline is closed: nothing bounds the free space"]
    boundary = max(closed, key=polygon_area)
    edges = [(boundary[i], boundary[i + 1]) for i in range(len(boundary) - 1)]

    def inside_or_on(p: Point) -> bool:
        return inside(p, boundary) or min(point_segment_distance(p, e) for e in edges) < 1e-9

    found = [
        f"place {name}"
        for name, place in network.places.items()
        if not inside((place.x, place.y), boundary)
    ]
    for i, route_id in enumerate(route_ids(network)):
        (ax, ay), (bx, by) = route_segment(network, i)
        steps = max(1, math.ceil(math.hypot(bx - ax, by - ay) / 0.1))
        points = [(ax + k / steps * (bx - ax), ay + k / steps * (by - ay)) for k in range(steps)]
        if not all(inside(p, boundary) for p in points):
            found.append(f"route {route_id}")
    found += [f"wall {wall}" for wall in network.walls if not all(map(inside_or_on, wall))]
    found += [
        f"door {name}"
        for name, door in network.doors.items()
        if not all(map(inside_or_on, door.segment))
    ]
    found += [
        f"beacon {name}"
        for name, beacon in network.beacons.items()
        if not inside_or_on((beacon.x, beacon.y))
    ]
    return found


def door_violations(network: PlaceNetwork) -> list[str]:
    """Doors narrower than 1.2 m, not ending on walls, or lying along a wall, not in a gap."""
    walls = wall_segments(network)
    found = []
    for name, door in network.doors.items():
        (ax, ay), (bx, by) = door.segment
        width = math.hypot(bx - ax, by - ay)
        middle = ((ax + bx) / 2, (ay + by) / 2)
        if width < 1.2:
            found.append(f"{name} is {width:.2f} m wide")
        if any(min(point_segment_distance(end, w) for w in walls) > 1e-9 for end in door.segment):
            found.append(f"{name} does not end on walls")
        if min(point_segment_distance(middle, w) for w in walls) < width / 2 - 1e-9:
            found.append(f"{name} does not span a gap")
    return found


def box(*, routes: list[Route], places: dict[str, Place], door_open: bool = True) -> PlaceNetwork:
    """A 10 x 6 m building split by a wall at x = 5 with a 1.6 m door at y in [2.2, 3.8]."""
    return PlaceNetwork(
        name="box",
        places=places,
        routes=routes,
        walls=[
            [(0.0, 0.0), (10.0, 0.0), (10.0, 6.0), (0.0, 6.0), (0.0, 0.0)],
            [(5.0, 0.0), (5.0, 2.2)],
            [(5.0, 3.8), (5.0, 6.0)],
        ],
        doors={"d": Door(segment=((5.0, 2.2), (5.0, 3.8)), open=door_open)},
    )


WEST, EAST = Place(x=2.5, y=3.0), Place(x=7.5, y=3.0)


def test_checks_pass_a_route_through_an_open_door():
    network = box(places={"w": WEST, "e": EAST}, routes=[Route(from_="w", to="e")])
    assert route_violations(network) == []
    assert place_violations(network) == []
    assert boundary_violations(network) == []
    assert door_violations(network) == []


def test_checks_catch_a_route_through_a_closed_door():
    network = box(places={"w": WEST, "e": EAST}, routes=[Route(from_="w", to="e")], door_open=False)
    assert route_violations(network) == ["w->e is 0.00 m from ((5.0, 2.2), (5.0, 3.8))"]


def test_checks_catch_a_route_through_a_wall_or_grazing_a_jamb():
    through = box(
        places={"w": Place(x=2.5, y=1.2), "e": Place(x=7.5, y=1.2)},
        routes=[Route(from_="w", to="e")],
    )
    assert any("0.00 m" in v for v in route_violations(through))
    grazing = box(
        places={"w": Place(x=2.5, y=2.5), "e": Place(x=7.5, y=2.5)},
        routes=[Route(from_="w", to="e")],
    )
    assert route_violations(grazing) == ["w->e is 0.30 m from ((5.0, 0.0), (5.0, 2.2))"]


def test_checks_catch_a_place_too_near_a_wall():
    network = box(places={"w": Place(x=0.8, y=3.0), "e": EAST}, routes=[])
    assert place_violations(network) == ["w is 0.80 m from ((0.0, 6.0), (0.0, 0.0))"]


def test_checks_catch_an_open_boundary_and_things_outside_it():
    network = box(
        places={"w": WEST, "out": Place(x=12.0, y=3.0)}, routes=[Route(from_="w", to="out")]
    )
    assert boundary_violations(network) == ["place out", "route w->out"]
    opened = msgspec.structs.replace(network, walls=[network.walls[0][:-1], *network.walls[1:]])
    assert boundary_violations(opened) == [
        "no wall polyline is closed: nothing bounds the free space"
    ]


def test_checks_catch_a_door_lying_along_a_wall():
    network = box(places={"w": WEST, "e": EAST}, routes=[])
    along = msgspec.structs.replace(network, doors={"d": Door(segment=((5.0, 0.2), (5.0, 1.2)))})
    assert door_violations(along) == ["d is 1.00 m wide", "d does not span a gap"]


def test_demo_building_loads_with_its_name_and_frame():
    assert DEMO_BUILDING.is_file()
    assert NETWORK.name == "lifia-lab"
    assert NETWORK.frame == "lab"


def test_demo_building_holds_rooms_doors_places_regions_and_beacons():
    rooms = [name for name in NETWORK.places if name.startswith(ROOM_PREFIXES)]
    assert len(rooms) >= 4, rooms
    assert len(NETWORK.doors) == 2
    assert len(NETWORK.places) >= 12
    assert set(NETWORK.regions) == {"west-wing", "east-wing"}
    assert len(NETWORK.beacons) >= 3
    assert "dock" in NETWORK.places


def test_demo_regions_are_disjoint_sets_of_known_places():
    west, east = set(NETWORK.regions["west-wing"]), set(NETWORK.regions["east-wing"])
    assert west and east
    assert not west & east
    assert west | east <= set(NETWORK.places)


def test_demo_routes_name_known_places_at_indoor_speeds_with_varied_procedures():
    for route in NETWORK.routes:
        assert {route.from_, route.to} <= set(NETWORK.places), route
        assert 0.3 <= route.speed <= 0.6, route
    procedures = {r.procedure for r in NETWORK.routes}
    assert {Procedure.straight, Procedure.clothoid} <= procedures
    assert any(r.oneway for r in NETWORK.routes)
    assert any(r.surveillance for r in NETWORK.routes)
    assert any(p.surveillance for p in NETWORK.places.values())


def test_demo_walls_enclose_everything():
    assert boundary_violations(NETWORK) == []


def test_demo_routes_keep_clear_of_walls_and_closed_doors():
    assert route_violations(NETWORK) == []


def test_demo_robot_can_turn_in_place_at_every_place():
    assert place_violations(NETWORK) == []


def test_demo_doors_span_gaps_and_lie_on_routes():
    assert door_violations(NETWORK) == []
    for name, door in NETWORK.doors.items():
        assert any(
            segments_cross(route_segment(NETWORK, i), door.segment)
            for i in range(len(NETWORK.routes))
        ), f"no route goes through {name}"


def test_demo_corridor_is_wide_enough_along_its_routes():
    corridor = [
        r
        for r in NETWORK.routes
        if r.from_.startswith("corridor-") and r.to.startswith("corridor-")
    ]
    assert len(corridor) >= 3
    only_corridor = msgspec.structs.replace(NETWORK, routes=corridor)
    assert route_violations(only_corridor, clearance=CORRIDOR_WIDTH / 2) == []


def test_demo_beacons_are_on_walls():
    walls = wall_segments(NETWORK)
    for name, beacon in NETWORK.beacons.items():
        assert min(point_segment_distance((beacon.x, beacon.y), w) for w in walls) < 0.05, name


def test_demo_every_place_reaches_every_other():
    graph = build_graph(NETWORK)
    assert set(graph.nodes) == set(NETWORK.places)
    assert nx.is_strongly_connected(graph)
