"""Whether the robot fits the building (docs/files.md §2): the geometry a place network is checked
for once its structure is valid, as pure functions of the building and the robot's size.

- A route's corridor, the segment between its places widened by the robot's half width
  plus MARGIN on each side, keeps clear of every wall and of every door the map says is
  closed: the robot drives straight and clothoid routes along that segment (how it cuts
  the corner where two clothoid routes meet is the driving checks', in
  ronde.supervisor.drivable, as is the refusal of follow-wall routes, whose path this
  module does not know).
- A place lies at least the robot's half width from every wall and closed door, and its
  radius is no larger than its room: the distance to the nearest wall or closed door.
- A door is at least as wide as the robot.

Walls are lines, not areas: a place enclosed by a closed wall is in a room, found wrong
only by the routes that leave it through the wall.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import cached_property
from itertools import pairwise

import numpy as np

from ronde.places.model import PlaceNetwork, Point, Procedure, Route
from ronde.robot import RobotConfig
from ronde.yamlcheck import FieldPath

MARGIN = 0.1  # m: a corridor's room on each side beyond the robot's half width
Lines = Callable[[FieldPath], int]  # the 1-based line a field is written on


@dataclass(frozen=True)
class Fault:
    """Something the robot cannot do in the building, at the field it is written at."""

    field: FieldPath
    message: str


Check = Callable[[PlaceNetwork, RobotConfig, Lines], list[Fault]]  # what a loader runs


@dataclass(frozen=True)
class Obstacles:
    """The segments that bound free space: every wall's pieces and every closed door."""

    segments: np.ndarray  # (n, 2, 2): segment, end, x/y
    names: list[str]  # per segment, as a message names it: "the wall at line 9"
    groups: list[int]  # per segment, the wall or door it belongs to

    @cached_property
    def bounds(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Each segment's bounding box: its least x, least y, greatest x, greatest y."""
        low, high = self.segments.min(axis=1), self.segments.max(axis=1)
        return low[:, 0].copy(), low[:, 1].copy(), high[:, 0].copy(), high[:, 1].copy()

    def near(self, low: np.ndarray, high: np.ndarray, reach: float) -> np.ndarray:
        """The indices of the segments whose bounding box comes within `reach` of the box
        from `low` to `high` (x, y): the only ones that can."""
        x0, y0, x1, y1 = self.bounds
        return np.flatnonzero(
            (x0 <= high[0] + reach)
            & (y0 <= high[1] + reach)
            & (x1 >= low[0] - reach)
            & (y1 >= low[1] - reach)
        )


@dataclass(frozen=True)
class Contact:
    """Where a path comes nearest an obstacle segment."""

    segment: int  # index into Obstacles.segments
    point: Point  # on the obstacle: where they cross, else its point nearest the path
    distance: float  # from the path, 0 where they cross


def obstacles(network: PlaceNetwork, lines: Lines) -> Obstacles:
    """The network's walls, piece by piece, and its closed doors."""
    segments: list[tuple[Point, Point]] = []
    names: list[str] = []
    groups: list[int] = []
    for i, wall in enumerate(network.walls):
        for k, piece in enumerate(pairwise(wall)):
            segments.append(piece)
            names.append(f"the wall at line {lines(('walls', i, k))}")
            groups.append(i)
    for j, (name, door) in enumerate(network.doors.items()):
        if not door.open:
            segments.append(door.segment)
            names.append(f"the closed door {name}")
            groups.append(len(network.walls) + j)
    return Obstacles(np.array(segments, dtype=float).reshape(-1, 2, 2), names, groups)


def point_distances(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The distances from points p to segments a-b (arrays (..., 2), broadcast together)
    and the nearest point of each segment."""
    ab = b - a
    span = np.sum(ab * ab, axis=-1)
    along = np.sum((p - a) * ab, axis=-1) / np.where(span > 0.0, span, 1.0)
    nearest = a + np.clip(along, 0.0, 1.0)[..., None] * ab
    return np.hypot(*np.moveaxis(p - nearest, -1, 0)), nearest


def _cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]


def crossings(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Whether the segments a-b properly cross the segments c-d (arrays (..., 2),
    broadcast together): each one's ends strictly on either side of the other's line."""
    ab, cd = b - a, d - c
    sides_cd = np.sign(_cross(ab, c - a)) * np.sign(_cross(ab, d - a))
    sides_ab = np.sign(_cross(cd, a - c)) * np.sign(_cross(cd, b - c))
    return (sides_cd < 0) & (sides_ab < 0)


def contacts(
    a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The distances between the segments a-b and c-d (arrays (..., 2), broadcast
    together), 0 where they cross or touch, and the point of c-d nearest a-b (where they
    cross, if they do)."""
    a, b, c, d = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (a, b, c, d)))
    from_a, near_a = point_distances(a, c, d)
    from_b, near_b = point_distances(b, c, d)
    candidates = np.stack(
        [from_a, from_b, point_distances(c, a, b)[0], point_distances(d, a, b)[0]]
    )
    best = np.argmin(candidates, axis=0)[None]
    distance = np.take_along_axis(candidates, best, axis=0)[0]
    nearest = np.take_along_axis(np.stack([near_a, near_b, c, d]), best[..., None], axis=0)[0]
    crossing = crossings(a, b, c, d)
    r, w = b - a, c - a
    along = _cross(w, d - c) / np.where(crossing, _cross(r, d - c), 1.0)
    nearest = np.where(crossing[..., None], a + along[..., None] * r, nearest)
    return np.where(crossing, 0.0, distance), nearest


def sweep(path: np.ndarray | Sequence[Point], clearance: float, found: Obstacles) -> list[Contact]:
    """Where the corridor of half width `clearance` along the polyline `path` meets the
    obstacles: for each wall or door it meets, its nearest approach (the first along the
    path of equals), in the order the walls and doors are written."""
    points = np.asarray(path, dtype=float)
    near = found.near(points.min(axis=0), points.max(axis=0), clearance)
    if not len(near):
        return []
    pieces = found.segments[near]
    distance, nearest = contacts(points[:-1, None], points[1:, None], pieces[:, 0], pieces[:, 1])
    best: dict[int, tuple[float, int, Contact]] = {}  # group -> its nearest approach
    for j in np.flatnonzero(distance.min(axis=0) < clearance):
        i = int(np.argmin(distance[:, j]))  # the first along the path of equals
        group, found_at = found.groups[near[j]], (float(distance[i, j]), i)
        if group not in best or found_at < best[group][:2]:
            point = (float(nearest[i, j, 0]), float(nearest[i, j, 1]))
            best[group] = (*found_at, Contact(int(near[j]), point, found_at[0]))
    return [best[group][2] for group in sorted(best)]


def nearest_obstacle(p: Point, found: Obstacles, reach: float) -> Contact | None:
    """The obstacle segment nearest the point p, None when none is within `reach`."""
    point = np.asarray(p, dtype=float)
    near = found.near(point, point, reach)
    if not len(near):
        return None
    pieces = found.segments[near]
    distance, nearest = point_distances(point, pieces[:, 0], pieces[:, 1])
    i = int(np.argmin(distance))
    if distance[i] > reach:
        return None
    point_on = (float(nearest[i, 0]), float(nearest[i, 1]))
    return Contact(int(near[i]), point_on, float(distance[i]))


def geometry_faults(network: PlaceNetwork, robot: RobotConfig, lines: Lines) -> list[Fault]:
    """Every way the robot does not fit the network (see the module's docstring); `lines`
    gives the line a field is written on, for messages that name a wall."""
    found = obstacles(network, lines)
    return [
        *_route_faults(network, robot, found),
        *_place_faults(network, robot, found),
        *_door_faults(network, robot),
    ]


def clearance(robot: RobotConfig) -> float:
    """How far a route's corridor reaches on each side of it: half the robot's width and
    MARGIN."""
    return robot.width / 2 + MARGIN


def meets(what: str, contact: Contact, found: Obstacles, robot: RobotConfig) -> str:
    """A message: where `what`, a path, meets an obstacle."""
    wall, at = found.names[contact.segment], where(contact.point)
    if contact.distance == 0.0:
        return f"{what} crosses {wall} at {at}"
    return (
        f"{what} passes {contact.distance:.2f} m from {wall} at {at}: its corridor needs"
        f" {clearance(robot):.2f} m (half the robot's width and {MARGIN:.2f} m)"
    )


def ways(route: Route) -> list[tuple[str, str]]:
    """The directions the robot can take a route in."""
    return [(route.from_, route.to)] + ([] if route.oneway else [(route.to, route.from_)])


def position(network: PlaceNetwork, name: str) -> Point:
    """Where the place `name` is."""
    place = network.places[name]
    return (place.x, place.y)


def where(point: Point) -> str:
    """A point as a message gives it: `(1.00, 2.50) m`."""
    return f"({point[0]:.2f}, {point[1]:.2f}) m"


def _route_faults(network: PlaceNetwork, robot: RobotConfig, found: Obstacles) -> list[Fault]:
    faults = []
    for i, route in enumerate(network.routes):
        if route.procedure == Procedure.follow_wall:
            continue
        a, b = position(network, route.from_), position(network, route.to)
        for contact in sweep([a, b], clearance(robot), found):
            what = f"route {route.from_} -> {route.to}"
            faults.append(Fault(("routes", i), meets(what, contact, found, robot)))
    return faults


def _place_faults(network: PlaceNetwork, robot: RobotConfig, found: Obstacles) -> list[Fault]:
    half = robot.width / 2
    faults = []
    for name, place in network.places.items():
        contact = nearest_obstacle((place.x, place.y), found, max(half, place.radius))
        if contact is None:
            continue
        wall, at = found.names[contact.segment], where(contact.point)
        if contact.distance == 0.0:
            faults.append(Fault(("places", name), f"place {name} lies on {wall} at {at}"))
        elif contact.distance < half:
            faults.append(
                Fault(
                    ("places", name),
                    f"place {name} is {contact.distance:.2f} m from {wall} at {at}, closer"
                    f" than half the robot's width ({half:.2f} m)",
                )
            )
        elif place.radius > contact.distance:
            faults.append(
                Fault(
                    ("places", name, "radius"),
                    f"radius {place.radius:g} m is larger than the room place {name} is in:"
                    f" {wall} is {contact.distance:.2f} m away at {at}",
                )
            )
    return faults


def _door_faults(network: PlaceNetwork, robot: RobotConfig) -> list[Fault]:
    faults = []
    for name, door in network.doors.items():
        width = math.dist(*door.segment)
        if width < robot.width:
            faults.append(
                Fault(
                    ("doors", name),
                    f"door {name} is {width:.2f} m wide, narrower than the robot"
                    f" ({robot.width:.2f} m)",
                )
            )
    return faults
