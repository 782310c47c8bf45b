"""Relocalization after a kidnap: on the demo building's map, the sonar ranges the
simulator's ring hears from the true pose (two ring turns, noise and dropouts drawn from a
fixed seed) are searched for around the estimate the robot was carried from; a known
offset is found, a place whose walls do not fix the pose is refused; and in the closed
loop (the simulated robot, its vehicle and perception in one process), a robot carried
while it stands is found, reset and corrected from there."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ronde.closed_loop import ClosedLoop
from ronde.demo import DEMO_BUILDING
from ronde.perception import echoes, relocalize
from ronde.places.load import load_network
from ronde.robot import RobotConfig
from ronde.sim.script import Kidnap, KidnapEvent, WorldScript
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
    assert found.why.startswith("no clearly better pose") and not found.refuted


def test_a_lab_whose_far_walls_fix_no_position_is_ambiguous_and_refused() -> None:
    lab = NETWORK.places["lab-robotics"]
    estimate = (lab.x, lab.y, 0.0)
    truth = (lab.x + 0.6, lab.y - 0.4, math.radians(-20.0))
    found = relocalize.search(estimate, firings(truth, estimate), SCORER)
    assert not found.accepted
    assert found.why.startswith("ambiguous") and found.refuted  # a robot lost
    assert found.second_score - found.score < relocalize.AMBIGUITY


def test_the_same_readings_give_the_same_pose() -> None:
    office = NETWORK.places["office-2"]
    estimate = (office.x, office.y, 0.0)
    truth = (office.x - 0.5, office.y + 0.3, math.radians(10.0))
    readings = firings(truth, estimate)
    a, b = (relocalize.search(estimate, readings, SCORER) for _ in range(2))
    assert (a.pose, a.score, a.second_score, a.why) == (b.pose, b.score, b.second_score, b.why)


@pytest.mark.parametrize("seed", range(4))
def test_a_robot_carried_as_it_stands_is_relocalized_right_or_not_at_all(seed: int) -> None:
    """Carried 1 m and turned 15 degrees at office-3, the ring hears little (no sensor
    faces a wall square within its half-angle): the search finds the pose, or refuses it
    as ambiguous and says the robot is lost; it never resets the robot somewhere wrong."""
    office = NETWORK.places["office-3"]
    carried = Kidnap(dx=1.0, dy=0.0, dtheta=15.0)
    loop = ClosedLoop(
        NETWORK,
        (office.x, office.y, math.pi / 2),
        seed=seed,
        script=WorldScript(events=(KidnapEvent(at=5.0, kidnap=carried),)),
    )
    loop.run(20.0)
    events = loop.record.events
    ring = loop.perceiver.ring
    assert events[0].kind == "kidnap" and 5.0 + 2 * ring < events[0].t <= 5.0 + 4 * ring
    (x, y, theta), (ex, ey, etheta) = loop.record.truth[-1], loop.record.estimate[-1]
    if [e.kind for e in events] == ["kidnap", "lost"]:  # refused: the estimate stands
        assert events[1].detail["why"].startswith("ambiguous")
        assert (ex, ey, etheta) == pytest.approx((office.x, office.y, math.pi / 2), abs=0.05)
        return
    assert [e.kind for e in events] == ["kidnap", "relocalized"]
    assert math.hypot(ex - x, ey - y) < 0.05
    assert abs(math.remainder(etheta - theta, 2 * math.pi)) < math.radians(2.0)
