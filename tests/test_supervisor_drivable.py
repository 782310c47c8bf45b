"""What the supervisor can drive in a building: the clothoid turn a corner is cut on, the
corners where it is, refused procedures and speeds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ronde.motion import DEFAULT_MOTION
from ronde.places.model import Place, PlaceNetwork, Procedure, Route
from ronde.robot import RobotConfig
from ronde.supervisor.behaviours.clothoid_route import SMOOTH_LIMIT
from ronde.supervisor.clothoid import clothoid_turn, sharpness_for
from ronde.supervisor.drivable import corners, driving_faults, turn_path

CLOTHOID = Procedure.clothoid


@pytest.mark.parametrize("speed", [0.3, 0.8])
def test_a_corner_is_cut_on_the_clothoid_pair_the_behaviour_draws(speed: float):
    drawn = turn_path((0, 0), (6, 0), (6, 5), speed)
    assert drawn is not None
    points, turn = drawn
    motion = DEFAULT_MOTION  # as the supervisor's behaviours move
    sharpness = sharpness_for(math.radians(motion.turn_accel), speed)
    cap = min(motion.max_curvature, math.radians(motion.turn_speed) / speed)
    assert turn == clothoid_turn(math.pi / 2, sharpness, cap)
    t = turn.tangent_length
    assert points[0].tolist() == pytest.approx([6 - t, 0.0])  # leaves the first leg
    assert points[-1].tolist() == pytest.approx([6.0, t], abs=1e-5)  # onto the second
    steps = np.hypot(*np.diff(points, axis=0).T)
    assert steps.max() <= 0.05 + 1e-9
    assert steps.sum() == pytest.approx(turn.length, rel=1e-3)  # chords of the curve
    local = turn.points(len(points) - 1)
    assert points[:, 0] == pytest.approx(6 - t + local[:, 0])
    assert points[:, 1] == pytest.approx(local[:, 1])
    inside = np.hypot(points[:, 0] - 6, points[:, 1])  # it cuts inside the corner
    assert inside.max() == pytest.approx(t, abs=1e-5) and inside.min() < t


def test_a_turn_drawn_to_fit_short_routes_is_smaller_and_sharper():
    points, turn = turn_path((0, 0), (0.4, 0), (0.4, 0.4), 0.4) or (None, None)
    assert turn is not None and turn.tangent_length == pytest.approx(0.2)
    assert points[-1].tolist() == pytest.approx([0.4, 0.2], abs=1e-4)  # few panels


def test_no_turn_where_the_robot_stops_or_drives_on_straight():
    too_sharp = SMOOTH_LIMIT + math.radians(5)
    assert turn_path((0, 0), (5, 0), (5 + math.cos(too_sharp), math.sin(too_sharp)), 0.4) is None
    assert turn_path((0, 0), (5, 0), (10, 0.01), 0.4) is None  # 0.1 deg: dropped


def network(places: dict[str, tuple[float, float]], routes: list[Route]) -> PlaceNetwork:
    named = {name: Place(x=x, y=y) for name, (x, y) in places.items()}
    return PlaceNetwork(name="t", places=named, routes=routes)


def messages(net: PlaceNetwork) -> list[tuple[tuple, str]]:
    return [(f.field, f.message) for f in driving_faults(net, RobotConfig(), lambda field: 7)]


SQUARE = {"a": (0.0, 0.0), "b": (4.0, 0.0), "c": (4.0, 4.0), "d": (0.0, 4.0)}


def test_corners_are_where_clothoid_routes_at_one_speed_meet_once_each():
    routes = [
        Route(from_="a", to="b", procedure=CLOTHOID),
        Route(from_="b", to="c", procedure=CLOTHOID),
        Route(from_="c", to="d", procedure=CLOTHOID, oneway=True),
        Route(from_="d", to="a", procedure=CLOTHOID, speed=0.3),  # another speed
        Route(from_="a", to="c"),  # straight: the robot stops at its ends
    ]
    assert corners(network(SQUARE, routes)) == [("a", "b", "c", 0, 1), ("b", "c", "d", 1, 2)]


def test_a_one_way_pair_meets_only_the_way_it_is_driven():
    routes = [
        Route(from_="a", to="b", procedure=CLOTHOID, oneway=True),
        Route(from_="c", to="b", procedure=CLOTHOID, oneway=True),  # both lead into b
    ]
    assert corners(network(SQUARE, routes)) == []


def test_follow_wall_routes_and_speeds_beyond_the_vehicle_are_refused():
    routes = [
        Route(from_="a", to="b", procedure=Procedure.follow_wall),
        Route(from_="b", to="c", speed=1.6),
    ]
    assert messages(network(SQUARE, routes)) == [
        (
            ("routes", 0, "procedure"),
            "the supervisor drives straight and clothoid routes, not follow-wall: the robot"
            " would fail to take this route",
        ),
        (("routes", 1, "speed"), "speed 1.6 m/s is beyond the vehicle's limit of 1.5 m/s"),
    ]


def test_a_corner_on_short_routes_needs_more_than_the_vehicle_turns():
    short = {"a": (0.0, 0.0), "b": (0.4, 0.0), "c": (0.4, 0.4)}
    same = [
        Route(from_="a", to="b", procedure=CLOTHOID),
        Route(from_="b", to="c", procedure=CLOTHOID),
    ]
    assert messages(network(short, same)) == [
        (
            ("routes", 0),
            "the clothoid turn at b, from a to c with the route at line 7, needs an angular"
            " acceleration of 1370 deg/s^2 (the vehicle's limit: 360 deg/s^2): drawn at 0.18 of"
            " its size to fit in half the shorter route, it is too tight to drive",
        )
    ]
    other = [same[0], Route(from_="b", to="c", procedure=CLOTHOID, speed=0.3)]
    assert messages(network(short, other)) == []  # the robot stops at b
