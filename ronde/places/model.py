"""The place network (docs/files.md §2): named places, routes between them, regions, the walls
and doors that bound free space, and beacons. Lengths in metres, headings in degrees as
the user writes them."""

from __future__ import annotations

import math
from enum import StrEnum

import msgspec


class Procedure(StrEnum):
    """How the robot navigates a route (paper §2.2, §4.9)."""

    straight = "straight"
    clothoid = "clothoid"
    follow_wall = "follow-wall"


class Surveillance(StrEnum):
    """What the robot does for surveillance along a route or at a place."""

    watch = "watch"
    turn = "turn"


Point = tuple[float, float]


class Place(msgspec.Struct, frozen=True, kw_only=True, forbid_unknown_fields=True):
    """A named posture in the building's frame."""

    x: float
    y: float
    heading: float | None = None  # degrees, counter-clockwise from +x
    radius: float = 0.5  # how close counts as "at" the place
    surveillance: list[Surveillance] = []


class Route(
    msgspec.Struct, frozen=True, kw_only=True, forbid_unknown_fields=True, rename={"from_": "from"}
):
    """A way from one place to another and how to travel it."""

    from_: str
    to: str
    procedure: Procedure = Procedure.straight
    speed: float = 0.4  # m/s
    length: float | None = None  # defaults to the straight-line distance
    surveillance: list[Surveillance] = []
    oneway: bool = False


class Door(msgspec.Struct, frozen=True, kw_only=True, forbid_unknown_fields=True):
    """A doorway: a wall segment while closed."""

    segment: tuple[Point, Point]
    open: bool = True


class Beacon(msgspec.Struct, frozen=True, kw_only=True, forbid_unknown_fields=True):
    """A landmark at a known position, seen by the beacon sensor."""

    x: float
    y: float
    sigma: float = 0.02


class PlaceNetwork(msgspec.Struct, frozen=True, kw_only=True, forbid_unknown_fields=True):
    """A building: its places, routes, regions, walls, doors and beacons."""

    name: str
    frame: str = "map"
    places: dict[str, Place]
    routes: list[Route] = []
    regions: dict[str, list[str]] = {}
    walls: list[list[Point]] = []  # polylines of two or more points
    doors: dict[str, Door] = {}
    beacons: dict[str, Beacon] = {}

    def route_length(self, route: Route) -> float:
        """The route's declared length, else the straight-line distance between its ends."""
        if route.length is not None:
            return route.length
        a, b = self.places[route.from_], self.places[route.to]
        return math.hypot(b.x - a.x, b.y - a.y)
