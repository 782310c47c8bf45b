"""Intruders: walking their paths at their speed and leaving, heard by the sonars at any
incidence inside the beam but not through walls, felt by the bumper, reported as truth."""

from __future__ import annotations

import math

import pytest

from ronde.places.model import PlaceNetwork
from ronde.robot import RobotConfig
from ronde.sim.core import SimConfig, SimCore
from ronde.sim.drive import EXACT
from ronde.sim.intruders import Walk
from ronde.sim.script import Intruder, IntruderEvent, WorldScript
from ronde.sim.sonar import specular_range
from ronde.sim.world import Circle, Segment, World

from helpers import always_clear

HALF = math.radians(12.5)
MAX = 5.0
PERFECT = SimConfig(tolerances=EXACT, slip=0.0)  # nominal wheels that never slip
EXACT_ROBOT = RobotConfig(sonar_sigma=0.0, sonar_dropout=0.0)
OPEN_FLOOR = PlaceNetwork(name="floor", places={})
TICK = SimConfig().tick


def walker(at: float, path: list[tuple[float, float]], speed: float = 0.5) -> IntruderEvent:
    return IntruderEvent(at=at, intruder=Intruder(name="i1", path=path, speed=speed))


def echo(sensor, circles, segments=(), clear=always_clear):
    return specular_range(sensor, list(segments), HALF, MAX, clear, circles)


def circle(x: float, y: float, radius: float = 0.25) -> Circle:
    return Circle((x, y), radius, "intruder:i1")


def test_a_walk_is_where_its_speed_has_taken_it_along_the_path():
    walk = Walk(walker(10.0, [(0, 0), (3, 0), (3, 4)]))
    assert (walk.start, walk.end) == (10.0, 10.0 + 7 / 0.5)
    assert walk.position(10.0) == (0.0, 0.0)
    assert walk.position(14.0) == pytest.approx((2.0, 0.0))
    assert walk.position(16.0) == pytest.approx((3.0, 0.0))  # the corner
    assert walk.position(18.0) == pytest.approx((3.0, 1.0))
    assert walk.position(24.0) == pytest.approx((3.0, 4.0))
    assert walk.position(5.0) == (0.0, 0.0) and walk.position(99.0) == pytest.approx((3.0, 4.0))


def test_a_repeated_point_costs_no_time():
    walk = Walk(walker(0.0, [(0, 0), (1, 0), (1, 0), (1, 2)], speed=1.0))
    assert walk.end == pytest.approx(3.0)
    assert walk.position(1.5) == pytest.approx((1.0, 0.5))


def intruder_events(core: SimCore, ticks: int) -> list:
    return [e for _ in range(ticks) for e in core.tick().events if e.kind == "intruder"]


def test_an_intruder_enters_moves_every_tick_at_its_speed_and_leaves_once():
    core = SimCore(OPEN_FLOOR, RobotConfig(), (0.0, 0.0, 0.0), config=PERFECT)
    core.schedule(WorldScript(events=(walker(0.4, [(5, 5), (5, 6), (4, 6)]),)))  # 2 m in 4 s
    events = intruder_events(core, 80)
    states = [e.detail["state"] for e in events]
    assert states == ["enter"] + ["move"] * 50 + ["leave"]
    enter, moves, leave = events[0], events[1:-1], events[-1]
    assert enter.t == pytest.approx(0.4)
    assert (enter.detail["x"], enter.detail["y"]) == (5.0, 5.0)
    assert [m.t for m in moves] == pytest.approx([0.4 + TICK * k for k in range(1, 51)])
    travelled = [abs(m.detail["x"] - 5) + abs(m.detail["y"] - 5) for m in moves]
    assert travelled == pytest.approx([0.5 * TICK * k for k in range(1, 51)])
    assert (moves[24].detail["x"], moves[24].detail["y"]) == pytest.approx((5.0, 6.0))
    assert leave.t == pytest.approx(4.4)
    assert leave.detail == {"name": "i1", "x": 4.0, "y": 6.0, "state": "leave"}
    assert core.world.circles() == []


def test_a_circle_echoes_at_its_near_side_whatever_the_incidence_inside_the_beam():
    assert echo((0.0, 0.0, 0.0), [circle(3.0, 0.0)]) == pytest.approx(2.75)
    for degrees in (5.0, 10.0, 12.0, -12.0):
        a = math.radians(degrees)
        seen = echo((0.0, 0.0, 0.0), [circle(3 * math.cos(a), 3 * math.sin(a))])
        assert seen == pytest.approx(2.75), degrees
    # a wall met at 10 degrees is heard too, but at its perpendicular distance
    assert echo((0.0, 0.0, math.radians(10)), [], [Segment((3, -3), (3, 3), "wall")]) == 3.0


def test_a_circle_outside_the_beam_behind_or_beyond_range_is_not_heard():
    a = math.radians(13.0)
    assert echo((0.0, 0.0, 0.0), [circle(3 * math.cos(a), 3 * math.sin(a))]) is None
    assert echo((0.0, 0.0, 0.0), [circle(-3.0, 0.0)]) is None
    assert echo((0.0, 0.0, 0.0), [circle(5.3, 0.0)]) is None
    assert echo((0.0, 0.0, 0.0), [circle(5.2, 0.0)]) == pytest.approx(4.95)
    assert echo((0.0, 0.0, 0.0), [circle(0.1, 0.0)]) is None  # the sensor is inside it


def test_the_nearest_echo_is_heard_intruder_or_wall():
    wall = Segment((4.0, -3.0), (4.0, 3.0), "wall")
    assert echo((0.0, 0.0, 0.0), [circle(2.0, 0.0)], [wall]) == pytest.approx(1.75)
    assert echo((0.0, 0.0, 0.0), [circle(4.5, 0.0)], [Segment((2, -3), (2, 3), "wall")]) == 2.0


def test_no_intruder_is_heard_through_a_wall_and_it_hides_the_wall_behind():
    # a wall seen edge-on echoes nothing itself but stands between the sensor and the circle
    world = World(PlaceNetwork(name="edge", places={}, walls=[[(0.5, 0.0), (1.5, 0.0)]]))
    world.add_intruder("i1", 0.25, (3.0, 0.0))
    circles = world.circles()
    assert circles == [circle(3.0, 0.0)]
    assert echo((0.0, 0.0, 0.0), circles, world.segments(), world.clear) is None
    beside = echo((0.0, 0.4, 0.0), circles, world.segments(), world.clear)
    assert beside == pytest.approx(math.hypot(3.0, 0.4) - 0.25)
    # an intruder before a wall hides the wall's perpendicular
    behind = World(PlaceNetwork(name="wall", places={}, walls=[[(4.0, -3.0), (4.0, 3.0)]]))
    behind.add_intruder("i1", 0.25, (2.0, 0.0))
    assert echo((0.0, 0.0, 0.0), [], behind.segments(), behind.clear) is None
    assert echo((0.0, 0.0, 0.0), [], behind.segments()) == 4.0
    behind.remove_intruder("i1")
    assert echo((0.0, 0.0, 0.0), [], behind.segments(), behind.clear) == 4.0


def test_the_sim_sonars_hear_an_intruder_in_front():
    core = SimCore(OPEN_FLOOR, EXACT_ROBOT, (0.0, 0.0, 0.0), config=PERFECT)
    core.schedule(WorldScript(events=(walker(0.0, [(3.0, 0.0), (3.0, 0.5)], speed=0.01),)))
    first = core.tick()
    assert first.sonar.ranges[0].sensor == 0
    assert first.sonar.ranges[0].range == pytest.approx(3.0 - 0.25 - 0.9)  # from the nose


def test_the_bumper_feels_an_intruder_and_the_robot_stops_short_of_it():
    core = SimCore(OPEN_FLOOR, RobotConfig(), (0.0, 0.0, 0.0), config=PERFECT)
    core.schedule(WorldScript(events=(walker(0.0, [(3.0, 0.0), (3.0, 0.5)], speed=0.01),)))
    outputs = []
    for _ in range(100):
        core.set_motors(0.5, 0.5)
        outputs.append(core.tick())
    collisions = [e for out in outputs for e in out.events if e.kind == "collision"]
    assert [e.detail["with"] for e in collisions] == ["intruder:i1"]
    assert collisions[0].detail["x"] == pytest.approx(2.75, abs=0.02)
    hit = next(i for i, out in enumerate(outputs) if any(e.kind == "collision" for e in out.events))
    assert all(out.truth.v_s == 0.0 for out in outputs[hit + 1 :])
    assert core.truth().x + 0.9 < 2.75 + 1e-3


def test_an_intruder_walking_into_a_standing_robot_never_shoves_it():
    core = SimCore(OPEN_FLOOR, RobotConfig(), (0.0, 0.0, 0.0), config=PERFECT)
    core.schedule(WorldScript(events=(walker(0.0, [(3.0, 0.2), (-3.0, 0.2)], speed=0.8),)))
    outputs = [core.tick() for _ in range(100)]  # 8 s: it walks through and leaves at 7.5 s
    collisions = [e for out in outputs for e in out.events if e.kind == "collision"]
    assert [(e.detail["with"], e.detail["x"]) for e in collisions] == [
        ("intruder:i1", pytest.approx(0.91, abs=0.02))  # it meets the bumper's nose
    ]
    assert all((o.truth.x, o.truth.y, o.truth.theta) == (0.0, 0.0, 0.0) for o in outputs)
