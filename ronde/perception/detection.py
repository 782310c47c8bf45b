"""Events from the composite model (§2.4, docs/design.md §3.6): what the model holds that the map
does not say.

- "route-blocked": a confident segment that no map surface explains lies across a route
  leg ahead, within the corridor the robot's body sweeps along it (a box, a trolley; a
  closed door is reported as "door-closed" instead, being explained by the map's door).
- "door-closed": a door the map says is open is heard closed: a confident segment in line
  with the door (within the explanation gate of ronde.perception.walls) has at least
  DOOR_FEET recent readings whose feet lie on the door itself, clear of its jambs. Reported
  when it is first heard so, again when heard so after being lost from the model, once for
  every route of the map through the door (detail "route" [from, to]; without it when no
  route goes through).

- "kidnap": the robot is not where its estimate says (carried, or its wheels slipped
  badly): for KIDNAP_TURNS ring turns in a row, at least GATED corrections of a turn
  failed their chi-square gate and more failed than passed. Each correction's gate is the
  99.9 % bound, so a consistent filter fails one in a thousand; GATED failures among the
  dozen or so tests of a turn, KIDNAP_TURNS turns running, it all but never does. Reported
  once, at the estimated pose, until a turn passes again. Only corrections are judged:
  in a building without beacons, where a robot carried away hears walls the map explains
  nowhere near, no correction is tested and no kidnap is seen.

`RouteWatch` looks along every route of the map (the straight line between its places) for
a blocking segment, for a body ROUTE_MARGIN wider each side than the robot, and reports
each segment across each route once, while the model keeps it.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from ronde import wire
from ronde.perception import walls
from ronde.perception.model import Primitive
from ronde.perception.queries import crossing
from ronde.perception.walls import Surface
from ronde.places.model import PlaceNetwork, Point

CONFIDENT = 3  # the confidence a segment needs to be an event
DOOR_FEET = 2  # readings on a door that show it closed
RECENT = 10.0  # s: how old those readings may be
JAMB = 0.15  # m: feet this close to a door's ends may be the wall's beside it
ON_DOOR = 0.15  # m from the door's line
ROUTE_MARGIN = 0.1  # m each side of the body that a route is looked along
KIDNAP_TURNS = 3  # ring turns in a row out of gate that make a kidnap
GATED = 3  # corrections out of gate in a turn that make it out of gate


@dataclass(frozen=True)
class Blocking:
    """A segment across a route: where it meets the route, and how far along it."""

    primitive: int
    x: float
    y: float
    along: float  # m along the route from its start


def route_blocked(
    primitives: Iterable[Primitive],
    path: Sequence[Point],
    width: float,
    ahead: float,
    min_confidence: int = CONFIDENT,
) -> Blocking | None:
    """The first confident unexplained segment across the polyline `path` (from the robot
    onward) within `ahead` metres along it, for a body `width` wide."""
    candidates = [p for p in primitives if p.confidence >= min_confidence and p.explained is None]
    travelled = 0.0
    for (ax, ay), (bx, by) in itertools.pairwise(path):
        length = math.hypot(bx - ax, by - ay)
        if length == 0.0:
            continue
        c, s = (bx - ax) / length, (by - ay) / length
        R = np.array([[c, s], [-s, c]])
        best: tuple[float, Primitive] | None = None
        for p in candidates:
            a, b = (R @ (end - np.array([ax, ay])) for end in p.segment.ends)
            u = crossing(a, b, width / 2)
            if u is not None and u <= length and (best is None or u < best[0]):
                best = (u, p)
        if best is not None and travelled + best[0] <= ahead:
            u, p = best
            return Blocking(p.id, float(ax + c * u), float(ay + s * u), float(travelled + u))
        travelled += length
        if travelled > ahead:
            break
    return None


def closed_doors(
    primitives: Iterable[Primitive],
    doors: Sequence[Surface],
    robot_xy: np.ndarray,
    C_pose: np.ndarray,
    now: float,
) -> dict[str, Primitive]:
    """The doors the map says are open that a confident segment shows closed, and that
    segment."""
    found: dict[str, Primitive] = {}
    for p in primitives:
        if p.confidence < CONFIDENT:
            continue
        C = p.line.C + walls.pose_covariance(p.line, robot_xy, C_pose)
        for door in doors:
            if door.door is None or door.door in found or not door.open:
                continue
            if walls.mahalanobis(p.segment, C, door) > walls.GATE_2D_99:
                continue
            line = door.segment.line
            on = 0
            for support in p.support:
                foot = np.array(support.foot)
                along = line.along(foot)
                inside = door.segment.s0 + JAMB <= along <= door.segment.s1 - JAMB
                if support.t >= now - RECENT and inside and abs(line.distance(foot)) <= ON_DOOR:
                    on += 1
            if on >= DOOR_FEET:
                found[door.door] = p
    return found


def route_ends(network: PlaceNetwork) -> list[tuple[tuple[str, str], Point, Point]]:
    """Every route of the map as (from, to) and the positions of its two places."""
    places = network.places
    return [
        ((r.from_, r.to), (places[r.from_].x, places[r.from_].y), (places[r.to].x, places[r.to].y))
        for r in network.routes
        if r.from_ in places and r.to in places
    ]


def crosses(p: Point, q: Point, a: Point, b: Point) -> bool:
    """Whether the segments p-q and a-b cross or touch (a route may end on a door)."""

    def side(u: Point, v: Point, w: Point) -> float:
        return (v[0] - u[0]) * (w[1] - u[1]) - (v[1] - u[1]) * (w[0] - u[0])

    return side(p, q, a) * side(p, q, b) <= 0 and side(a, b, p) * side(a, b, q) <= 0


class RouteWatch:
    """Reports each confident unexplained segment across a route of the map once per
    route, until the model loses it."""

    def __init__(self, network: PlaceNetwork, width: float) -> None:
        self.routes = route_ends(network)
        self.width = width + 2 * ROUTE_MARGIN
        self.reported: set[tuple[tuple[str, str], int]] = set()

    def update(self, primitives: list[Primitive], now: float) -> list[wire.PerceptionEvent]:
        alive = {p.id for p in primitives}
        self.reported = {(route, i) for route, i in self.reported if i in alive}
        events = []
        for route, a, b in self.routes:
            found = route_blocked(primitives, [a, b], self.width, math.dist(a, b))
            if found is None or (route, found.primitive) in self.reported:
                continue
            self.reported.add((route, found.primitive))
            detail = {"route": list(route), "segment": found.primitive, "along": found.along}
            events.append(
                wire.PerceptionEvent(
                    t=now, kind="route-blocked", x=found.x, y=found.y, detail=detail
                )
            )
        return events


class DoorWatch:
    """Reports each door heard closed once, until the model loses the segment showing it,
    for each route of the map through it."""

    def __init__(self, surfaces: Sequence[Surface], network: PlaceNetwork) -> None:
        self.doors = [s for s in surfaces if s.door is not None and s.open]
        self.reported: dict[str, int] = {}  # door -> the segment that showed it closed
        self.routes: dict[str, list[tuple[str, str]]] = {}  # door -> the routes through it
        for door in self.doors:
            ends = [tuple(map(float, e)) for e in door.segment.ends]
            self.routes[door.door or ""] = [
                route for route, a, b in route_ends(network) if crosses(a, b, *ends)
            ]

    def update(
        self, primitives: list[Primitive], robot_xy: np.ndarray, C_pose: np.ndarray, now: float
    ) -> list[wire.PerceptionEvent]:
        alive = {p.id for p in primitives}
        self.reported = {d: i for d, i in self.reported.items() if i in alive}
        events = []
        for door, p in closed_doors(primitives, self.doors, robot_xy, C_pose, now).items():
            if door in self.reported:
                continue
            self.reported[door] = p.id
            x, y = p.segment.midpoint
            base = {"door": door, "segment": p.id, "confidence": p.confidence}
            routes = self.routes.get(door, [])
            for detail in [base | {"route": list(r)} for r in routes] if routes else [base]:
                events.append(
                    wire.PerceptionEvent(
                        t=now, kind="door-closed", x=float(x), y=float(y), detail=detail
                    )
                )
        return events


class KidnapWatch:
    """Counts each ring turn's corrections out of gate and passed, and reports a kidnap
    when KIDNAP_TURNS turns in a row were out of gate."""

    def __init__(self) -> None:
        self.gated = 0  # this turn's corrections out of gate
        self.passed = 0  # and accepted
        self.run = 0  # turns out of gate in a row
        self.told = False

    def tested(self, gated: int, passed: int) -> None:
        """A batch's corrections: how many failed their gate, how many were accepted."""
        self.gated += gated
        self.passed += passed

    def update(self, t: float, x: float, y: float) -> list[wire.PerceptionEvent]:
        """The end of a ring turn, the estimate at (x, y): a "kidnap" event on the turn
        that makes KIDNAP_TURNS."""
        out = self.gated >= GATED and self.gated > self.passed
        detail = {"gated": self.gated, "passed": self.passed, "turns": self.run + 1}
        self.gated = self.passed = 0
        if not out:
            self.run, self.told = 0, False
            return []
        self.run += 1
        if self.run < KIDNAP_TURNS or self.told:
            return []
        self.told = True
        return [wire.PerceptionEvent(t=t, kind="kidnap", x=x, y=y, detail=detail)]
