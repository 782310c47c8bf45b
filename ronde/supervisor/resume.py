"""What a supervisor started again on its journal makes of each goal (docs/runs.md, "The
supervisor's journal"): pure, from the goals' last journaled states, the sim time the
journal was last written and the time and place the robot is at now.

A goal evaluated keeps its verdict: a finished task is not done again. A goal of a task
whose window ended while the supervisor was down fails, for that reason. A goal still
waiting for its start stays formulated. One on its way through the lifecycle had lost its
behaviour with the supervisor, and goes back to selected, to be expanded and dispatched
again: a route the robot was driving is planned again from where the robot stands on it
(the `on` leg of the goal template, main.clp), nearest the robot's position.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from itertools import pairwise

from ronde.places.model import Point
from ronde.places.regions import distance_to_segment

DOWN = "window passed while the supervisor was down"
UNDER_WAY = ("selected", "expanded", "committed")  # before a behaviour ran for it
DRIVEN = ("dispatched", "finished")  # its behaviour ran when the supervisor stopped


@dataclass(frozen=True)
class GoalState:
    """Every slot of one goal fact of the rules (the goal template, main.clp)."""

    id: str
    task: str
    kind: str
    places: tuple[str, ...]
    region: str | None
    start: float
    end: float
    after: str
    origin: str
    attempt: int
    on: tuple[str, ...]
    status: str
    verdict: str
    reason: str


def resume(
    goals: Sequence[GoalState],
    windows: Mapping[str, float],
    since: float,
    now: float,
    at: Point,
    where: Mapping[str, Point],
) -> list[GoalState]:
    """The goals as a supervisor resuming at sim time `now`, the robot at `at`, asserts
    them; the journal was last written at `since`; `windows` gives each task's window end
    and `where` each place's position."""
    return [_resumed(goal, windows, since, now, at, where) for goal in goals]


def _resumed(
    goal: GoalState,
    windows: Mapping[str, float],
    since: float,
    now: float,
    at: Point,
    where: Mapping[str, Point],
) -> GoalState:
    if goal.status == "evaluated":
        return goal
    end = windows.get(goal.task, math.inf)
    if since < end <= now:
        return dataclasses.replace(goal, status="evaluated", verdict="failed", reason=DOWN)
    if goal.status in UNDER_WAY:
        return dataclasses.replace(goal, status="selected")
    if goal.status in DRIVEN:
        on = _nearest_leg(goal.places, at, where) if goal.kind == "route" else None
        return dataclasses.replace(goal, status="selected", on=on or goal.on)
    return goal


def _nearest_leg(
    places: Sequence[str], at: Point, where: Mapping[str, Point]
) -> tuple[str, str] | None:
    """The leg of `places` nearest `at`; None when there is none."""
    legs = [(a, b) for a, b in pairwise(places) if a in where and b in where]
    if not legs:
        return None
    return min(legs, key=lambda leg: distance_to_segment(at, where[leg[0]], where[leg[1]]))
