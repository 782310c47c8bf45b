"""The geometry a building is checked for, function by function: segments against
segments, a corridor against walls, the nearest wall of a place."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ronde.places.geometry import (
    MARGIN,
    Contact,
    Obstacles,
    contacts,
    crossings,
    geometry_faults,
    nearest_obstacle,
    obstacles,
    point_distances,
    sweep,
)
from ronde.places.model import Door, Place, PlaceNetwork, Procedure, Route
from ronde.robot import RobotConfig

ROBOT = RobotConfig()
CLEARANCE = ROBOT.width / 2 + MARGIN


def segments(*pairs: tuple[tuple[float, float], tuple[float, float]]) -> np.ndarray:
    return np.array(pairs, dtype=float).reshape(-1, 2, 2)


def walls(*pairs: tuple[tuple[float, float], tuple[float, float]]) -> Obstacles:
    """Obstacles named by their index, one group each."""
    return Obstacles(
        segments(*pairs), [f"w{i}" for i in range(len(pairs))], list(range(len(pairs)))
    )


def test_point_distances_reach_the_segment_or_its_nearer_end():
    p = np.array([[1.0, 2.0], [-3.0, 0.0], [5.0, 4.0], [1.0, 1.0]])
    a = np.array([[0.0, 0.0]] * 3 + [[1.0, 1.0]])
    b = np.array([[2.0, 0.0]] * 3 + [[1.0, 1.0]])  # the last is a single point
    distance, nearest = point_distances(p, a, b)
    assert distance.tolist() == [2.0, 3.0, 5.0, 0.0]
    assert nearest.tolist() == [[1.0, 0.0], [0.0, 0.0], [2.0, 0.0], [1.0, 1.0]]


def against(a: tuple[float, float], b: tuple[float, float], found: np.ndarray) -> tuple:
    """The segment a-b and each of `found`, as the arrays contacts and crossings take."""
    return np.array(a, dtype=float), np.array(b, dtype=float), found[:, 0], found[:, 1]


def test_crossing_segments_meet_where_they_cross():
    found = segments(((1, -1), (2, 1)), ((3, -1), (3.5, 1)), ((6, 1), (6, 3)), ((2, 0.3), (3, 0.8)))
    path = against((0, 0), (4, 0), found)
    assert crossings(*path).tolist() == [True, True, False, False]
    distance, nearest = contacts(*path)
    assert distance.tolist() == pytest.approx([0.0, 0.0, math.sqrt(5), 0.3])
    assert nearest.ravel().tolist() == pytest.approx([1.5, 0, 3.25, 0, 6, 1, 2, 0.3])


def test_touching_and_overlapping_segments_meet_at_distance_zero():
    found = segments(((2, 0), (2, 5)), ((1, 0), (3, 0)), ((4, 0), (6, 0)))
    path = against((0, 0), (2, 0), found)
    distance, nearest = contacts(*path)
    assert distance.tolist() == [0.0, 0.0, 2.0]
    assert nearest[0].tolist() == [2.0, 0.0]  # it ends on the first
    assert nearest[1].tolist() == [2.0, 0.0]  # along the second: a point of the overlap
    assert crossings(*path).tolist() == [False, False, False]


def test_contacts_broadcast_every_piece_of_a_path_against_every_segment():
    found = segments(((1, -1), (1, 1)), ((3, 2), (5, 2)))
    path = np.array([(0.0, 0.0), (2.0, 0.0), (2.0, 3.0)])
    distance, nearest = contacts(path[:-1, None], path[1:, None], found[:, 0], found[:, 1])
    assert distance.shape == (2, 2) and nearest.shape == (2, 2, 2)
    assert distance.ravel().tolist() == pytest.approx([0.0, math.hypot(1, 2), 1.0, 1.0])
    assert nearest[0, 0].tolist() == [1.0, 0.0]
    assert nearest[1, 1].tolist() == [3.0, 2.0]


def test_a_corridor_meets_each_wall_once_at_its_nearest_approach():
    found = Obstacles(
        segments(((3, -2), (3, 2)), ((6, 0.3), (8, 0.3)), ((7, 0.2), (9, 0.2)), ((4, 5), (5, 5))),
        ["a", "b", "b", "c"],
        [0, 1, 1, 2],
    )
    assert sweep([(0, 0), (10, 0)], CLEARANCE, found) == [
        Contact(0, (3.0, 0.0), 0.0),
        Contact(2, (7.0, 0.2), pytest.approx(0.2)),  # the nearer piece of wall b, its start
    ]


def test_a_corridor_is_open_at_exactly_its_clearance():
    found = walls(((0, CLEARANCE), (10, CLEARANCE)), ((0, -CLEARANCE + 1e-9), (10, -1)))
    assert [c.segment for c in sweep([(0, 0), (10, 0)], CLEARANCE, found)] == [1]


def test_a_polyline_corridor_reports_the_first_of_its_crossings():
    found = walls(((2, -1), (2, 5)))
    path = [(0, 0), (4, 0), (4, 2), (0, 2)]  # crosses x = 2 at y = 0, then at y = 2
    assert sweep(path, CLEARANCE, found) == [Contact(0, (2.0, 0.0), 0.0)]


def test_nothing_to_meet_without_walls():
    empty = walls()
    assert sweep([(0, 0), (1, 0)], CLEARANCE, empty) == []
    assert nearest_obstacle((0, 0), empty, 10.0) is None


def test_the_nearest_obstacle_of_a_point_within_reach():
    found = walls(((0, 0), (4, 0)), ((5, 1), (5, 3)), ((0, 5), (1, 6)))
    assert nearest_obstacle((4.5, 2.0), found, 3.0) == Contact(1, (5.0, 2.0), 0.5)
    assert nearest_obstacle((4.5, 2.0), found, 0.5) == Contact(1, (5.0, 2.0), 0.5)
    assert nearest_obstacle((4.5, 2.0), found, 0.4) is None
    # within reach of the third's bounding box, 0.81 m from the wall itself
    assert nearest_obstacle((1.1, 4.95), found, 0.1) is None


def test_obstacles_are_wall_pieces_named_by_their_line_and_closed_doors():
    network = PlaceNetwork(
        name="t",
        places={"p": Place(x=0, y=0)},
        walls=[[(0, 0), (1, 0), (1, 1)], [(2, 0), (2, 1)]],
        doors={
            "open": Door(segment=((3, 0), (3, 1))),
            "shut": Door(segment=((4, 0), (4, 1)), open=False),
        },
    )
    lines = {("walls", 0, 0): 7, ("walls", 0, 1): 8, ("walls", 1, 0): 9}
    found = obstacles(network, lines.__getitem__)
    assert found.segments.tolist() == [
        [[0, 0], [1, 0]],
        [[1, 0], [1, 1]],
        [[2, 0], [2, 1]],
        [[4, 0], [4, 1]],
    ]
    assert found.names == [
        "the wall at line 7",
        "the wall at line 8",
        "the wall at line 9",
        "the closed door shut",
    ]
    assert found.groups == [0, 0, 1, 3]


def network(**parts: object) -> PlaceNetwork:
    fields: dict = {"name": "t", "places": {"a": Place(x=0, y=0), "b": Place(x=5, y=0)}}
    return PlaceNetwork(**(fields | parts))


def messages(net: PlaceNetwork, robot: RobotConfig = ROBOT) -> list[tuple[tuple, str]]:
    return [(f.field, f.message) for f in geometry_faults(net, robot, lambda field: 1)]


def test_a_building_with_nothing_in_the_way_has_no_faults():
    assert messages(network(routes=[Route(from_="a", to="b")])) == []


def test_the_robots_width_sets_the_corridor():
    fence = [[(-1.0, 0.55), (6.0, 0.55)]]
    assert messages(network(routes=[Route(from_="a", to="b")], walls=fence)) == []
    wide = RobotConfig(width=1.0)
    assert messages(network(routes=[Route(from_="a", to="b")], walls=fence), wide) == [
        (
            ("routes", 0),
            "route a -> b passes 0.55 m from the wall at line 1 at (0.00, 0.55) m: its"
            " corridor needs 0.60 m (half the robot's width and 0.10 m)",
        )
    ]


def test_a_follow_wall_route_is_not_swept():  # its path is the driving checks' to refuse
    wall = [[(2.0, -1.0), (2.0, 1.0)]]
    route = Route(from_="a", to="b", procedure=Procedure.follow_wall)
    assert messages(network(routes=[route], walls=wall)) == []
