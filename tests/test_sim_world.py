"""The world: walls, doors and boxes as pymunk segments, lines of sight, the robot's body."""

import pytest

from ronde.places.model import Door, PlaceNetwork
from ronde.robot import RobotConfig
from ronde.sim.world import Segment, World, robot_outline


def building() -> PlaceNetwork:
    """Two rooms side by side, 5 x 6 m each, a door d1 in the wall between them."""
    return PlaceNetwork(
        name="two-rooms",
        places={},
        walls=[
            [(0, 0), (10, 0), (10, 6), (0, 6), (0, 0)],
            [(5, 0), (5, 2.3)],
            [(5, 3.7), (5, 6)],
        ],
        doors={"d1": Door(segment=((5, 2.3), (5, 3.7)), open=True)},
    )


def labels(world: World) -> list[str]:
    return [s.label for s in world.segments()]


def test_every_wall_piece_is_a_segment_and_open_doors_are_absent():
    world = World(building())
    assert labels(world) == ["wall"] * 6
    assert Segment((10, 0), (10, 6), "wall") in world.segments()


def test_closing_a_door_adds_its_segment_and_opening_removes_it():
    world = World(building())
    world.set_door("d1", False)
    assert labels(world) == ["wall"] * 6 + ["door:d1"]
    assert not world.clear((2, 3), (8, 3))
    world.set_door("d1", True)
    assert "door:d1" not in labels(world)
    assert world.clear((2, 3), (8, 3))


def test_a_door_closed_in_the_network_starts_closed():
    network = building()
    closed = PlaceNetwork(
        name=network.name,
        places={},
        walls=network.walls,
        doors={"d1": Door(segment=((5, 2.3), (5, 3.7)), open=False)},
    )
    assert "door:d1" in labels(World(closed))


def test_unknown_door_is_named_with_a_suggestion():
    with pytest.raises(ValueError, match=r"unknown door 'd2' \(did you mean 'd1'\?\)"):
        World(building()).set_door("d2", False)
    with pytest.raises(ValueError, match=r"unknown door 'front' \(known: d1\)"):
        World(building()).set_door("front", True)


def test_bad_walls_are_named():
    with pytest.raises(ValueError, match=r"walls\[0\]: a wall needs at least two points"):
        World(PlaceNetwork(name="bad", places={}, walls=[[(0, 0)]]))
    with pytest.raises(ValueError, match=r"walls\[0\] piece 1: .* no length"):
        World(PlaceNetwork(name="bad", places={}, walls=[[(0, 0), (1, 0), (1, 0)]]))


def test_line_of_sight_stops_at_walls_but_reaches_a_surface_point():
    world = World(building())
    assert world.clear((2, 1), (4, 5))
    assert not world.clear((2, 1), (8, 1))  # through the wall at x = 5
    assert world.clear((2, 1), (5, 1))  # to a point on that wall's surface


def test_a_box_is_four_segments_that_block_sight():
    world = World(building())
    world.add_box(2.5, 3.0, 1.0, 0.5)
    boxes = [s for s in world.segments() if s.label == "box"]
    assert {s.a for s in boxes} == {(2.0, 2.75), (3.0, 2.75), (3.0, 3.25), (2.0, 3.25)}
    assert not world.clear((1, 3), (4, 3))
    with pytest.raises(ValueError, match=r"box at \(1, 1\): width and height must be > 0"):
        world.add_box(1, 1, 0.0, 1.0)


def test_the_robot_outline_puts_the_wheel_axis_near_the_rear():
    xs, ys = zip(*robot_outline(RobotConfig()), strict=True)
    assert (min(xs), max(xs)) == pytest.approx((-0.3, 0.9))
    assert (min(ys), max(ys)) == pytest.approx((-0.4, 0.4))


def test_the_robot_does_not_block_its_own_sight():
    world = World(building())
    world.add_robot(RobotConfig(), (2.0, 3.0, 0.0))
    assert world.clear((2.0, 3.0), (4.5, 3.0))
    assert world.clear((1.0, 3.0), (4.5, 3.0))  # through the robot's own body
