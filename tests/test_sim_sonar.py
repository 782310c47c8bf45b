"""The sonar ring: the specular echo rule, occlusion, firing order, noise and dropouts."""

import math

import numpy as np
import pytest

from ronde.places.model import PlaceNetwork
from ronde.robot import RobotConfig, SonarMount
from ronde.sim.sonar import SonarRing, sensor_pose, specular_range
from ronde.sim.world import Segment, World

from helpers import always_clear

HALF = math.radians(12.5)
MAX = 5.0


def echo(sensor, segments, clear=always_clear):
    return specular_range(sensor, segments, HALF, MAX, clear)


def wall_at_x(x: float) -> Segment:
    return Segment((x, -3.0), (x, 3.0), "wall")


def test_a_perpendicular_wall_in_the_beam_echoes_at_its_distance():
    assert echo((0.0, 0.0, 0.0), [wall_at_x(2.0)]) == pytest.approx(2.0)
    assert echo((1.0, 0.5, math.pi), [wall_at_x(-1.5)]) == pytest.approx(2.5)


def test_a_wall_inside_the_half_angle_echoes_at_the_perpendicular_distance():
    assert echo((0.0, 0.0, math.radians(10)), [wall_at_x(2.0)]) == pytest.approx(2.0)


def test_a_wall_at_thirty_degrees_incidence_gives_no_echo():
    assert echo((0.0, 0.0, math.radians(30)), [wall_at_x(2.0)]) is None
    ux, uy = math.cos(math.radians(120)), math.sin(math.radians(120))
    tilted = Segment((2.0 - 2 * ux, -2 * uy), (2.0 + 2 * ux, 2 * uy), "wall")  # normal at 30°
    assert echo((0.0, 0.0, 0.0), [tilted]) is None
    assert echo((0.0, 0.0, math.radians(30)), [tilted]) == pytest.approx(math.sqrt(3))


def test_a_wall_behind_the_sensor_gives_no_echo():
    assert echo((0.0, 0.0, 0.0), [wall_at_x(-2.0)]) is None


def test_beyond_max_range_gives_no_echo():
    assert echo((0.0, 0.0, 0.0), [wall_at_x(5.01)]) is None
    assert echo((0.0, 0.0, 0.0), [wall_at_x(4.99)]) == pytest.approx(4.99)


def test_the_foot_of_the_perpendicular_must_lie_on_the_segment():
    short = Segment((2.0, 0.3), (2.0, 1.0), "wall")
    assert echo((0.0, 0.0, 0.0), [short]) is None
    assert echo((0.0, 0.5, 0.0), [short]) == pytest.approx(2.0)


def test_the_nearest_of_two_echoes_is_heard():
    assert echo((0.0, 0.0, 0.0), [wall_at_x(3.0), wall_at_x(1.2)]) == pytest.approx(1.2)


def test_an_occluded_wall_gives_no_echo():
    # a wall seen edge-on between the sensor and the far wall echoes nothing itself
    # but hides the far wall's perpendicular
    network = PlaceNetwork(
        name="occluder", places={}, walls=[[(2.0, -3.0), (2.0, 3.0)], [(0.5, 0.0), (1.5, 0.0)]]
    )
    world = World(network)
    segments = world.segments()
    assert echo((0.0, 0.0, 0.0), segments, world.clear) is None
    assert echo((0.0, 0.2, 0.0), segments, world.clear) == pytest.approx(2.0)
    assert echo((0.0, 0.0, 0.0), segments) == pytest.approx(2.0)  # without the occlusion test


def test_sensor_pose_turns_the_mounting_with_the_body():
    x, y, theta = sensor_pose((1.0, 2.0, math.pi / 2), SonarMount(x=0.9, y=0.4, theta=0.1))
    assert (x, y, theta) == pytest.approx((1.0 - 0.4, 2.0 + 0.9, math.pi / 2 + 0.1))


def exact_robot(**changes) -> RobotConfig:
    return RobotConfig(sonar_sigma=0.0, sonar_dropout=0.0, **changes)


def test_the_ring_fires_each_sensor_in_turn():
    ring = SonarRing(exact_robot(), np.random.default_rng(0))
    walls = [wall_at_x(3.0)]
    fired = [ring.fire(0.06 * i, (0.0, 0.0, 0.0), walls, always_clear) for i in range(26)]
    assert [f.sensor for f in fired] == [*range(24), 0, 1]
    assert fired[0].range == pytest.approx(3.0 - 0.9)  # sonar 0 faces forward from the nose
    assert fired[12].range is None  # sonar 12 faces backward
    assert fired[5].t == pytest.approx(0.30)


def test_range_noise_and_dropouts_follow_the_configuration():
    robot = RobotConfig(
        sonar_sigma=0.05, sonar_dropout=0.2, sonars=(SonarMount(x=0, y=0, theta=0),)
    )
    ring = SonarRing(robot, np.random.default_rng(1))
    ranges = [
        ring.fire(0.0, (0.0, 0.0, 0.0), [wall_at_x(2.0)], always_clear).range for _ in range(4000)
    ]
    heard = np.array([r for r in ranges if r is not None])
    assert 1 - len(heard) / len(ranges) == pytest.approx(0.2, abs=0.02)
    assert heard.mean() == pytest.approx(2.0, abs=0.005)
    assert heard.std() == pytest.approx(0.05, rel=0.05)
