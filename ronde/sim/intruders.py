"""Intruders in the simulated world: circles walking their scripted paths at constant speed.

Where an intruder is follows from the time alone (no randomness): it enters at its start,
walks the polyline and leaves when it reaches the end. In the world it is a kinematic
circle, so the bumper feels it ("intruder:<name>") and it hides what lies behind it; the
sonars hear it by the rule for circles (sim.sonar). Each enter, each tick's position and the
leave are "intruder" events: ground truth for scoring.
"""

from __future__ import annotations

import bisect
import itertools
import math
from collections.abc import Set as AbstractSet

from ronde.places.model import Point
from ronde.sim.script import IntruderEvent
from ronde.sim.world import World
from ronde.wire import SimEvent

STEP_SLACK = 1e-9  # s: an intruder whose end is this close has arrived


class Walk:
    """One intruder's walk: its position is a pure function of sim time."""

    def __init__(self, event: IntruderEvent) -> None:
        intruder = event.intruder
        self.name = intruder.name
        self.radius = intruder.radius
        self.speed = intruder.speed
        self.points: list[Point] = [(float(x), float(y)) for x, y in intruder.path]
        legs = (math.dist(a, b) for a, b in itertools.pairwise(self.points))
        self.along = [0.0, *itertools.accumulate(legs)]  # path length up to each point
        self.start = event.at
        self.end = event.at + self.along[-1] / intruder.speed

    def position(self, t: float) -> Point:
        """Where the intruder is at sim time t: on its path, speed (t - start) along it."""
        s = min(max((t - self.start) * self.speed, 0.0), self.along[-1])
        i = min(bisect.bisect_right(self.along, s) - 1, len(self.points) - 2)
        (x0, y0), (x1, y1) = self.points[i], self.points[i + 1]
        span = self.along[i + 1] - self.along[i]
        f = 1.0 if span == 0.0 else (s - self.along[i]) / span
        return x0 + f * (x1 - x0), y0 + f * (y1 - y0)


class Intruders:
    """The intruders walking in a world now, moved before every physics step."""

    def __init__(self, world: World) -> None:
        self.world = world
        self.walking: list[Walk] = []

    def enter(self, walk: Walk, t: float) -> SimEvent:
        """The intruder appears where its walk has it at t."""
        if any(w.name == walk.name for w in self.walking):
            raise ValueError(f"intruder {walk.name!r} is already walking")
        self.world.add_intruder(walk.name, walk.radius, walk.position(t))
        self.walking.append(walk)
        return _event(walk, t, walk.position(t), "enter")

    def step(self, t: float, dt: float) -> list[SimEvent]:
        """Before the physics step from t to t + dt: those at their path's end leave, the
        others are put where they are at t, moving to where they will be at t + dt."""
        left = []
        for walk in list(self.walking):
            if t >= walk.end - STEP_SLACK:
                self.world.remove_intruder(walk.name)
                self.walking.remove(walk)
                left.append(_event(walk, t, walk.points[-1], "leave"))
                continue
            (x, y), (x1, y1) = walk.position(t), walk.position(t + dt)
            self.world.move_intruder(walk.name, (x, y), ((x1 - x) / dt, (y1 - y) / dt))
        return left

    def top_speed(self) -> float:
        """The fastest walking intruder's speed (m/s), 0 when none walks."""
        if not self.walking:
            return 0.0
        return max(walk.speed for walk in self.walking)

    def moves(self, t: float, heard: AbstractSet[str] = frozenset()) -> list[SimEvent]:
        """Where every intruder present is at t (once per tick), and whether a sonar echo
        came back from it during the tick (`heard`: the labels of what returned echoes)."""
        events = []
        for walk in self.walking:
            event = _event(walk, t, walk.position(t), "move")
            event.detail["heard"] = f"intruder:{walk.name}" in heard
            events.append(event)
        return events


def _event(walk: Walk, t: float, at: Point, state: str) -> SimEvent:
    detail = {"name": walk.name, "x": at[0], "y": at[1], "state": state}
    return SimEvent(t=t, kind="intruder", detail=detail)
