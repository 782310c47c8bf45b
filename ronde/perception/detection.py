"""Events from the composite model (§2.4, DESIGN §3): what the model holds that the map
does not say.

- "route-blocked": a confident segment that no map surface explains lies across a route
  leg ahead, within the corridor the robot's body sweeps along it (a box, a trolley; a
  closed door is reported as "door-closed" instead, being explained by the map's door).
- "door-closed": a door the map says is open is heard closed: a confident segment in line
  with the door (within the explanation gate of ronde.perception.walls) has at least
  DOOR_FEET recent readings whose feet lie on the door itself, clear of its jambs. Reported
  when it is first heard so, again when heard so after being lost from the model.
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
from ronde.places.model import Point

CONFIDENT = 3  # the confidence a segment needs to be an event
DOOR_FEET = 2  # readings on a door that show it closed
RECENT = 10.0  # s: how old those readings may be
JAMB = 0.15  # m: feet this close to a door's ends may be the wall's beside it
ON_DOOR = 0.15  # m from the door's line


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
            return Blocking(p.id, ax + c * u, ay + s * u, travelled + u)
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


class DoorWatch:
    """Reports each door heard closed once, until the model loses the segment showing it."""

    def __init__(self, surfaces: Sequence[Surface]) -> None:
        self.doors = [s for s in surfaces if s.door is not None and s.open]
        self.reported: dict[str, int] = {}  # door -> the segment that showed it closed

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
            detail = {"door": door, "segment": p.id, "confidence": p.confidence}
            events.append(
                wire.PerceptionEvent(
                    t=now, kind="door-closed", x=float(x), y=float(y), detail=detail
                )
            )
        return events
