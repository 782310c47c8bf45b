"""The building as a pymunk space: walls, doors and boxes as static segments, intruders as
moving circles, the robot's body.

Every fixed obstacle is a thin static segment labelled for what it is ("wall",
"door:<name>", "box"); an intruder is a circle on a kinematic body ("intruder:<name>"),
moved by its script. The robot is one dynamic box whose origin is on its wheel axis, wrapped
in a bumper: a sensor shape standing BUMPER_MARGIN proud of the body. Only the bumper meets
intruders, never the solid body: an intruder cannot shove the robot, and one walking into a
standing robot passes through it, the bumper reporting the touch. A bumper contact is the
robot touching an obstacle; it is recorded as it begins and, while it lasts, any motion
pressing into it is refused, so the solid body (which pymunk keeps out of walls, doors
and boxes) is never driven into an obstacle. Lines of sight are pymunk segment queries.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import pymunk

from ronde.diagnostics import did_you_mean
from ronde.places.model import PlaceNetwork, Point
from ronde.robot import RobotConfig

SEGMENT_RADIUS = 0.02  # m: the half-thickness of every wall, door and box side
SIGHT_SKIN = 0.1  # m: a line of sight first blocked this close to its target is clear (the
# target's own wall, met at a slant: a wall-mounted beacon seen from along the corridor)
COLLISION_SLOP = 0.001  # m of overlap pymunk tolerates before pushing bodies apart
BUMPER_MARGIN = 0.01  # m: how far the bumper stands proud of the body
ROBOT_MASS = 150.0  # kg; only collision response uses it
PUSH_TOLERANCE = 1e-9  # m/s: contact-point speed into an obstacle below this is not a push

BUMPER_TYPE = 1
OBSTACLE_TYPE = 2
OBSTACLE_CATEGORY = 0b001
ROBOT_CATEGORY = 0b010
INTRUDER_CATEGORY = 0b100
SIGHT_FILTER = pymunk.ShapeFilter(mask=OBSTACLE_CATEGORY | INTRUDER_CATEGORY)

Pose = tuple[float, float, float]  # x, y (m), theta (rad)
LineOfSight = Callable[[Point, Point], bool]  # clear(p, q): nothing between p and surface point q


@dataclass(frozen=True)
class Segment:
    """A straight piece of obstacle surface, named for what it belongs to."""

    a: Point
    b: Point
    label: str  # "wall", "door:<name>" or "box"

    @cached_property
    def frame(self) -> tuple[float, float, float, float, float]:
        """(x0, y0, ux, uy, length): its start a, the unit vector from a to b and its
        length, worked out once (a sonar model asks on every firing)."""
        (x0, y0), (x1, y1) = self.a, self.b
        length = math.hypot(x1 - x0, y1 - y0)
        return x0, y0, (x1 - x0) / length, (y1 - y0) / length, length


@dataclass(frozen=True)
class Circle:
    """A round obstacle: an intruder."""

    centre: Point
    radius: float
    label: str  # "intruder:<name>"


@dataclass(frozen=True)
class Contact:
    """The robot began touching an obstacle at a point (on the bumper)."""

    label: str
    x: float
    y: float


@dataclass(frozen=True)
class Pressure:
    """A bumper contact during one physics step: its normal (robot -> obstacle) and points."""

    normal: Point
    points: list[Point]


def robot_outline(robot: RobotConfig) -> list[Point]:
    """The body's rectangle in the vehicle frame: the wheel axis `rear_overhang` from the rear."""
    rear, front = -robot.rear_overhang, robot.length - robot.rear_overhang
    half = robot.width / 2
    return [(rear, -half), (front, -half), (front, half), (rear, half)]


class World:
    """The static obstacles of a building and the robot's body in one pymunk space."""

    def __init__(self, network: PlaceNetwork) -> None:
        self.space = pymunk.Space()
        self.space.collision_slop = COLLISION_SLOP
        self.space.on_collision(
            BUMPER_TYPE, OBSTACLE_TYPE, begin=self._on_begin, pre_solve=self._on_touching
        )
        self._labels: dict[pymunk.Shape, str] = {}
        self._fixed: list[Segment] = []
        self._doors: dict[str, tuple[Segment, pymunk.Segment]] = {}
        self._door_open: dict[str, bool] = {}
        self._segments: list[Segment] | None = None
        self._intruders: dict[str, pymunk.Circle] = {}
        self._contacts: list[Contact] = []
        self._pressures: list[Pressure] = []
        for i, polyline in enumerate(network.walls):
            if len(polyline) < 2:
                raise ValueError(f"walls[{i}]: a wall needs at least two points")
            for j, (a, b) in enumerate(itertools.pairwise(polyline)):
                self._add_fixed(Segment(tuple(a), tuple(b), "wall"), f"walls[{i}] piece {j}")
        for name, door in network.doors.items():
            a, b = door.segment
            segment = Segment(tuple(a), tuple(b), f"door:{name}")
            shape = self._shape(segment, f"doors.{name}")
            self._doors[name] = (segment, shape)
            self._door_open[name] = door.open
            if not door.open:
                self.space.add(shape)

    def _shape(self, segment: Segment, where: str) -> pymunk.Segment:
        if segment.a == segment.b:
            raise ValueError(f"{where}: segment from {segment.a} to itself has no length")
        shape = pymunk.Segment(self.space.static_body, segment.a, segment.b, SEGMENT_RADIUS)
        shape.collision_type = OBSTACLE_TYPE
        shape.filter = pymunk.ShapeFilter(categories=OBSTACLE_CATEGORY)
        self._labels[shape] = segment.label
        return shape

    def _add_fixed(self, segment: Segment, where: str) -> None:
        self.space.add(self._shape(segment, where))
        self._fixed.append(segment)
        self._segments = None

    def segments(self) -> list[Segment]:
        """Every obstacle surface present now: walls, closed doors, boxes."""
        if self._segments is None:
            closed = [seg for name, (seg, _) in self._doors.items() if not self._door_open[name]]
            self._segments = self._fixed + closed
        return self._segments

    def set_door(self, name: str, open: bool) -> None:
        """Open (remove) or close (add) a door's segment; an unknown door is a ValueError."""
        if name not in self._doors:
            hint = did_you_mean(name, list(self._doors))
            raise ValueError(f"unknown door {name!r}{hint}")
        if self._door_open[name] == open:
            return
        shape = self._doors[name][1]
        if open:
            self.space.remove(shape)
            self._pressures = []  # the next step finds the contacts that remain
        else:
            self.space.add(shape)
        self._door_open[name] = open
        self._segments = None

    def add_box(self, x: float, y: float, width: float, height: float) -> None:
        """A static axis-aligned rectangle centred on (x, y): four "box" segments."""
        if not (width > 0 and height > 0):
            raise ValueError(f"box at ({x}, {y}): width and height must be > 0")
        hw, hh = width / 2, height / 2
        corners = [(x - hw, y - hh), (x + hw, y - hh), (x + hw, y + hh), (x - hw, y + hh)]
        for a, b in zip(corners, corners[1:] + corners[:1], strict=True):
            self._add_fixed(Segment(a, b, "box"), f"box at ({x}, {y})")

    def add_intruder(self, name: str, radius: float, at: Point) -> None:
        """A circle of `radius` centred on `at`, on a kinematic body moved by `move_intruder`."""
        if name in self._intruders:
            raise ValueError(f"intruder {name!r} is already in the world")
        if not radius > 0:
            raise ValueError(f"intruder {name!r}: radius must be > 0, got {radius}")
        body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        body.position = at
        shape = pymunk.Circle(body, radius)
        shape.collision_type = OBSTACLE_TYPE
        shape.filter = pymunk.ShapeFilter(categories=INTRUDER_CATEGORY)
        self._labels[shape] = f"intruder:{name}"
        self._intruders[name] = shape
        self.space.add(body, shape)

    def move_intruder(self, name: str, at: Point, velocity: Point) -> None:
        """Put an intruder at `at`, moving at `velocity` (m/s) through the next step; the
        space's index follows it at once (queries may come before the next step)."""
        body = self._intruders[name].body
        body.position = at
        body.velocity = velocity
        self.space.reindex_shapes_for_body(body)

    def drift(self, dt: float) -> None:
        """Move every intruder on by its velocity for dt, as a pymunk step moves a
        kinematic body (p += v dt): a step taken without pymunk."""
        for shape in self._intruders.values():
            body = shape.body
            (x, y), (vx, vy) = body.position, body.velocity
            body.position = x + vx * dt, y + vy * dt
            self.space.reindex_shapes_for_body(body)

    def remove_intruder(self, name: str) -> None:
        """The intruder leaves the world."""
        shape = self._intruders.pop(name)
        del self._labels[shape]
        self.space.remove(shape.body, shape)
        self._pressures = []  # the next step finds the contacts that remain

    def circles(self) -> list[Circle]:
        """Every intruder present now."""
        return [
            Circle((shape.body.position.x, shape.body.position.y), shape.radius, f"intruder:{name}")
            for name, shape in self._intruders.items()
        ]

    def add_robot(self, robot: RobotConfig, pose: Pose) -> pymunk.Body:
        """The robot's dynamic body and bumper, origin (centre of gravity too) on the wheel axis."""
        outline = robot_outline(robot)
        body = pymunk.Body(ROBOT_MASS, pymunk.moment_for_poly(ROBOT_MASS, outline))
        body.position = pose[0], pose[1]
        body.angle = pose[2]
        solid = pymunk.Poly(body, outline)
        bumper = pymunk.Poly(body, outline, radius=BUMPER_MARGIN)
        bumper.sensor = True
        bumper.collision_type = BUMPER_TYPE
        solid.filter = pymunk.ShapeFilter(
            categories=ROBOT_CATEGORY, mask=pymunk.ShapeFilter.ALL_MASKS() ^ INTRUDER_CATEGORY
        )
        bumper.filter = pymunk.ShapeFilter(categories=ROBOT_CATEGORY)
        self.space.add(body, solid, bumper)
        return body

    def step(self, dt: float) -> None:
        """One physics step of the space."""
        self._pressures = []
        self.space.step(dt)

    def within(self, p: Point, distance: float) -> bool:
        """Whether an obstacle or an intruder comes within `distance` of the point p."""
        return self.space.point_query_nearest(p, distance, SIGHT_FILTER) is not None

    def clear(self, p: Point, q: Point) -> bool:
        """True when no obstacle lies on the line of sight from p to the surface point q."""
        hit = self.space.segment_query_first(p, q, 0.0, SIGHT_FILTER)
        return hit is None or math.dist(hit.point, q) <= SIGHT_SKIN

    @property
    def touching(self) -> bool:
        """Whether the bumper touched an obstacle during the last step."""
        return bool(self._pressures)

    def pushing(self, body: pymunk.Body, vx: float, vy: float, omega: float) -> bool:
        """Would moving `body` at (vx, vy, omega) press a bumper contact into its obstacle?"""
        x, y = body.position
        for pressure in self._pressures:
            nx, ny = pressure.normal
            for px, py in pressure.points:
                rx, ry = px - x, py - y
                if (vx - omega * ry) * nx + (vy + omega * rx) * ny > PUSH_TOLERANCE:
                    return True
        return False

    def take_contacts(self) -> list[Contact]:
        """The contacts begun since the last call, oldest first."""
        contacts, self._contacts = self._contacts, []
        return contacts

    def _on_begin(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
        points = [p.point_a for p in arbiter.contact_point_set.points]
        points = points or [arbiter.shapes[0].body.position]
        x = sum(p.x for p in points) / len(points)
        y = sum(p.y for p in points) / len(points)
        self._contacts.append(Contact(self._labels[arbiter.shapes[1]], x, y))

    def _on_touching(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
        points = [(p.point_a.x, p.point_a.y) for p in arbiter.contact_point_set.points]
        self._pressures.append(Pressure(tuple(arbiter.normal), points))
