"""Relocalization after a kidnap: on the demo building's map, the sonar ranges the
simulator's ring hears from the true pose (two ring turns, noise and dropouts drawn from a
fixed seed) are searched for around the estimate the robot was carried from; a known
offset is found, a place whose walls do not fix the pose is refused."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ronde.demo import DEMO_BUILDING
from ronde.perception import echoes, relocalize
from ronde.places.load import load_network
from ronde.robot import RobotConfig
from ronde.sim.sonar import SonarRing
from ronde.sim.world import World

NETWORK = load_network(DEMO_BUILDING)
ROBOT = RobotConfig()
SCORER = relocalize.Scorer(echoes.expected_surfaces(NETWORK), ROBOT)


def firings(
    truth: tuple[float, float, float], estimate: tuple[float, float, float], seed: int = 0
) -> list[relocalize.Firing]:
    """Two ring turns fired from the standing robot's true pose, as perception places
    them: from the estimate."""
    world = World(NETWORK)
    ring = SonarRing(ROBOT, np.random.default_rng(seed))
    found = []
    for k in range(2 * len(ROBOT.sonars)):
        heard = ring.fire(k * ROBOT.sonar_period, truth, world.segments(), world.clear)
        found.append(relocalize.firing(estimate, estimate, heard.sensor, heard.range, ROBOT))
    return found


def within(found: relocalize.Found, truth: tuple[float, float, float]) -> None:
    """The pose found is within 3 sigma of the truth by its covariance, each coordinate,
    and that covariance is a few centimetres and degrees."""
    error = np.array(found.pose) - np.array(truth)
    error[2] = math.remainder(error[2], 2 * math.pi)
    sigma = np.sqrt(np.diag(found.covariance))
    assert (np.abs(error) <= 3 * sigma).all(), (error, sigma)
    assert (sigma <= [0.1, 0.1, math.radians(5.0)]).all(), sigma


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_robot_carried_1_m_and_turned_15_degrees_is_found_where_it_is(seed: int) -> None:
    office = NETWORK.places["office-3"]
    estimate = (office.x, office.y, 0.0)
    truth = (office.x + 1.0, office.y, math.radians(15.0))
    found = relocalize.search(estimate, firings(truth, estimate, seed), SCORER)
    assert found.accepted, found.why
    within(found, truth)
    assert found.score <= relocalize.ACCEPT
    assert found.estimate_score - found.score >= relocalize.GAIN
    assert found.second_score - found.score >= relocalize.AMBIGUITY


def test_an_offset_both_ways_and_a_turn_back_are_found_in_another_office() -> None:
    office = NETWORK.places["office-1"]
    estimate = (office.x, office.y, math.radians(90.0))
    truth = (office.x + 0.6, office.y - 0.4, math.radians(70.0))
    found = relocalize.search(estimate, firings(truth, estimate), SCORER)
    assert found.accepted, found.why
    within(found, truth)


def test_a_robot_where_its_estimate_says_is_not_moved() -> None:
    office = NETWORK.places["office-3"]
    estimate = (office.x, office.y, 0.3)
    found = relocalize.search(estimate, firings(estimate, estimate), SCORER)
    assert not found.accepted
    assert found.why.startswith("no clearly better pose")


def test_a_lab_whose_far_walls_fix_no_position_is_ambiguous_and_refused() -> None:
    lab = NETWORK.places["lab-robotics"]
    estimate = (lab.x, lab.y, 0.0)
    truth = (lab.x + 0.6, lab.y - 0.4, math.radians(-20.0))
    found = relocalize.search(estimate, firings(truth, estimate), SCORER)
    assert not found.accepted
    assert found.why.startswith("ambiguous")
    assert found.second_score - found.score < relocalize.AMBIGUITY


def test_the_same_readings_give_the_same_pose() -> None:
    office = NETWORK.places["office-2"]
    estimate = (office.x, office.y, 0.0)
    truth = (office.x - 0.5, office.y + 0.3, math.radians(10.0))
    readings = firings(truth, estimate)
    a, b = (relocalize.search(estimate, readings, SCORER) for _ in range(2))
    assert (a.pose, a.score, a.second_score, a.why) == (b.pose, b.score, b.second_score, b.why)
