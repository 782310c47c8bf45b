"""A goal as the rule base last made it (paper §2.2: a subgoal of a task): the slots of the
`goal` template that Python hears of, reports on `supervisor/events` and explains."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Goal:
    """One goal of the rules, as a rule just left it."""

    id: str
    task: str
    kind: str  # route, wait, hold, visit, watch, or a kind of a user's rules
    status: str  # formulated, selected, expanded, committed, dispatched, finished, evaluated
    verdict: str  # none, done or failed
    reason: str
    places: tuple[str, ...]
    start: float  # planned, s from the mission start
    end: float
