"""The beacon sensor: range and bearing, wrapping, range limit, line of sight, noise."""

import math

import numpy as np
import pytest

from ronde.places.model import Beacon, PlaceNetwork
from ronde.robot import RobotConfig
from ronde.sim.beacons import BeaconSensor, sight
from ronde.sim.world import World

from helpers import always_clear


def test_range_and_bearing_are_relative_to_the_heading():
    seen = sight((1.0, 1.0, 0.5), Beacon(x=4.0, y=5.0), 8.0, always_clear)
    assert seen == pytest.approx((5.0, math.atan2(4.0, 3.0) - 0.5))


def test_bearing_is_wrapped_to_minus_pi_pi():
    distance, bearing = sight((0.0, 0.0, 3.0), Beacon(x=-1.0, y=-1.0), 8.0, always_clear)
    assert distance == pytest.approx(math.sqrt(2))
    assert bearing == pytest.approx(-3 * math.pi / 4 - 3.0 + 2 * math.pi)
    assert -math.pi <= bearing < math.pi


def test_beacons_out_of_range_are_not_seen():
    assert sight((0.0, 0.0, 0.0), Beacon(x=8.1, y=0.0), 8.0, always_clear) is None


def test_a_beacon_behind_a_wall_is_hidden():
    world = World(PlaceNetwork(name="wall", places={}, walls=[[(2.0, -1.0), (2.0, 1.0)]]))
    assert sight((0.0, 0.0, 0.0), Beacon(x=4.0, y=0.0), 8.0, world.clear) is None
    assert sight((0.0, 0.0, 0.0), Beacon(x=4.0, y=3.0), 8.0, world.clear) is not None
    assert sight((0.0, 0.0, 0.0), Beacon(x=2.0, y=0.5), 8.0, world.clear) is not None  # on it


def test_the_sensor_reports_every_visible_beacon_with_exact_values_without_noise():
    robot = RobotConfig(beacon_sigma_range=0.0, beacon_sigma_bearing=0.0)
    beacons = {"near": Beacon(x=1.0, y=1.0), "far": Beacon(x=20.0, y=0.0)}
    batch = BeaconSensor(robot, beacons, np.random.default_rng(0)).read(
        2.5, (0.0, 0.0, 0.0), always_clear
    )
    assert batch.t == 2.5
    assert [(s.beacon, s.range, s.bearing) for s in batch.sightings] == [
        ("near", pytest.approx(math.sqrt(2)), pytest.approx(math.pi / 4))
    ]


def test_noise_has_the_configured_spread():
    robot = RobotConfig(beacon_sigma_range=0.05, beacon_sigma_bearing=0.02)
    sensor = BeaconSensor(robot, {"b": Beacon(x=3.0, y=0.0)}, np.random.default_rng(5))
    readings = [sensor.read(0.0, (0.0, 0.0, 0.0), always_clear).sightings[0] for _ in range(3000)]
    ranges = np.array([s.range for s in readings])
    bearings = np.array([s.bearing for s in readings])
    assert (ranges.mean(), ranges.std()) == pytest.approx((3.0, 0.05), abs=0.004)
    assert (bearings.mean(), bearings.std()) == pytest.approx((0.0, 0.02), abs=0.002)
