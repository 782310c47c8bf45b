"""Unexpected sonar echoes: the map's expected surfaces, the simulator's specular rule from
the estimated pose, margins from the pose's uncertainty, and where an echo is placed."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ronde.perception import echoes
from ronde.perception.echoes import Predicted, Surface
from ronde.places.model import Door, PlaceNetwork
from ronde.robot import RobotConfig
from ronde.sim.sonar import specular_range
from ronde.sim.world import Segment

from helpers import always_clear

ROBOT = RobotConfig()
ROOM = PlaceNetwork(
    name="room",
    places={},
    walls=[
        [(0.0, 0.0), (10.0, 0.0), (10.0, 6.0), (7.0, 6.0)],
        [(6.0, 6.0), (5.0, 6.0)],
        [(4.0, 6.0), (0.0, 6.0), (0.0, 0.0)],
    ],
    doors={
        "shut": Door(segment=((4.0, 6.0), (5.0, 6.0)), open=False),
        "open": Door(segment=((6.0, 6.0), (7.0, 6.0)), open=True),
    },
)
SURFACES = echoes.expected_surfaces(ROOM)
FRONT, LEFT = 0, 6  # sensors facing ahead and to the left (RobotConfig's ring of 24)
BOX = [
    Surface((0.0, 0.0), (10.0, 0.0)),
    Surface((10.0, 0.0), (10.0, 6.0)),
    Surface((10.0, 6.0), (0.0, 6.0)),
    Surface((0.0, 6.0), (0.0, 0.0)),
]  # the room, doors shut


def test_expected_surfaces_are_the_walls_and_the_doors_the_map_says_are_closed() -> None:
    assert echoes.expected_surfaces(ROOM) == [
        Surface((0.0, 0.0), (10.0, 0.0)),
        Surface((10.0, 0.0), (10.0, 6.0)),
        Surface((10.0, 6.0), (7.0, 6.0)),
        Surface((6.0, 6.0), (5.0, 6.0)),
        Surface((4.0, 6.0), (0.0, 6.0)),
        Surface((0.0, 6.0), (0.0, 0.0)),
        Surface((4.0, 6.0), (5.0, 6.0)),  # the door "shut"
    ]


def test_the_sensor_jacobian_is_the_derivative_of_its_pose() -> None:
    X, mount, h = (2.0, 3.0, 0.7), ROBOT.sonars[4], 1e-6
    J = echoes.sensor_jacobian(X, mount)
    for i in range(3):
        dX = np.zeros(3)
        dX[i] = h
        ahead = echoes.sensor_pose(tuple(np.add(X, dX)), mount)
        behind = echoes.sensor_pose(tuple(np.subtract(X, dX)), mount)
        assert (np.array(ahead[:2]) - behind[:2]) / (2 * h) == pytest.approx(J[:, i], abs=1e-8)


def test_with_an_exact_pose_the_prediction_is_the_simulators_echo() -> None:
    """In a convex room nothing hides a wall: the nearest predicted range is what the
    simulator's sonar hears, and nothing is predicted where it hears nothing."""
    rng = np.random.default_rng(3)
    walls = [Segment(s.a, s.b, "wall") for s in BOX]
    heard = 0
    for _ in range(200):
        X = (rng.uniform(1.5, 8.5), rng.uniform(1.5, 4.5), rng.uniform(-math.pi, math.pi))
        for mount in ROBOT.sonars:
            sensor = echoes.sensor_pose(X, mount)
            truth = specular_range(sensor, walls, ROBOT.sonar_half_angle, math.inf, always_clear)
            predicted = echoes.predict(X, np.zeros((3, 3)), mount, BOX, ROBOT)
            if truth is None:
                assert predicted == []
            else:
                heard += 1
                assert predicted[0].range == pytest.approx(truth, abs=1e-12)
                assert predicted[0].sigma == pytest.approx(ROBOT.sonar_sigma)
    assert heard > 1000


def test_heading_uncertainty_widens_the_beam() -> None:
    """A wall whose normal is 13 degrees off the axis is out of the 12.5 degree beam from
    an exact pose, in it when the heading is uncertain by a degree."""
    X = (5.0, 3.0, math.radians(13.0))
    mount = ROBOT.sonars[FRONT]
    assert echoes.predict(X, np.zeros((3, 3)), mount, SURFACES, ROBOT) == []
    C = np.diag([0.0, 0.0, math.radians(1.0) ** 2])
    (wall,) = echoes.predict(X, C, mount, SURFACES, ROBOT)
    assert wall.range == pytest.approx(10.0 - echoes.sensor_pose(X, mount)[0])


def test_position_uncertainty_lengthens_the_segments() -> None:
    """The left sensor 0.2 m past the closed door's end: heard only when the position is
    uncertain by more than a few centimetres along the door."""
    X = (5.2, 5.0, 0.0)
    mount = ROBOT.sonars[LEFT]
    door = [Surface((4.0, 6.0), (5.0, 6.0))]
    assert echoes.predict(X, np.zeros((3, 3)), mount, door, ROBOT) == []
    C = np.diag([0.1**2, 0.0, 0.0])
    assert len(echoes.predict(X, C, mount, door, ROBOT)) == 1


def test_the_predicted_sigma_is_the_pose_uncertainty_through_the_range() -> None:
    X = np.array([3.0, 2.0, 0.3])  # the wall x = 10 is 17 degrees off the axis
    C = np.array([[0.01, 0.002, 0.001], [0.002, 0.02, -0.002], [0.001, -0.002, 0.003]])
    mount = ROBOT.sonars[FRONT]
    (wall,) = echoes.predict(tuple(X), C, mount, SURFACES[1:2], ROBOT)
    h, step = np.zeros(3), 1e-6
    for i in range(3):
        dX = np.zeros(3)
        dX[i] = step
        ahead = echoes.predict(tuple(X + dX), C, mount, SURFACES[1:2], ROBOT)[0].range
        behind = echoes.predict(tuple(X - dX), C, mount, SURFACES[1:2], ROBOT)[0].range
        h[i] = (ahead - behind) / (2 * step)
    assert wall.sigma == pytest.approx(math.sqrt(h @ C @ h + ROBOT.sonar_sigma**2), rel=1e-6)


def test_an_echo_is_unexpected_only_well_short_of_every_prediction() -> None:
    predicted = [Predicted(range=3.0, sigma=0.05), Predicted(range=4.0, sigma=0.05)]
    margin = echoes.SIGMAS * 0.05 + echoes.ECHO_MARGIN
    assert echoes.unexpected(3.0 - margin - 0.01, predicted)
    assert not echoes.unexpected(3.0 - margin + 0.01, predicted)
    assert not echoes.unexpected(3.0, predicted)
    assert not echoes.unexpected(3.5, predicted)  # longer: a surface missing, not an object
    assert echoes.unexpected(4.9, [])  # nothing there to hear


def test_an_echo_is_placed_on_the_beam_axis() -> None:
    X = (5.0, 3.0, math.pi / 2)  # facing the closed door's wall, y = 6
    echo = echoes.interpret(1.5, FRONT, 1.0, X, np.zeros((3, 3)), SURFACES, ROBOT)
    sx, sy, st = echoes.sensor_pose(X, ROBOT.sonars[FRONT])
    assert (echo.t, echo.sensor, echo.range) == (1.5, FRONT, 1.0)
    assert echo.origin == pytest.approx((sx, sy))
    assert echo.axis == pytest.approx(st)
    assert echo.point == pytest.approx((5.0, sy + 1.0))
    assert echo.predicted[0].range == pytest.approx(6.0 - sy)
    assert echo.unexpected


@pytest.mark.parametrize(
    ("x", "unexpected"),
    [(4.5, False), (6.5, True)],  # in front of the door the map says closed; the open one
)
def test_a_closed_door_the_map_says_is_open_is_unexpected(x: float, unexpected: bool) -> None:
    """Both doors are shut in the world; only the one the map holds open surprises."""
    X = (x, 3.0, math.pi / 2)
    mount = ROBOT.sonars[FRONT]
    world = [Segment(s.a, s.b, "wall") for s in BOX]
    sensor = echoes.sensor_pose(X, mount)
    heard = specular_range(sensor, world, ROBOT.sonar_half_angle, math.inf, always_clear)
    assert heard is not None
    C = np.diag([0.02**2, 0.02**2, math.radians(1.0) ** 2])
    assert echoes.interpret(0.0, FRONT, heard, X, C, SURFACES, ROBOT).unexpected is unexpected
