"""Why goals were not dispatched: the conditions the rules recorded as holding them back
(`hold-back` facts), for `ronde run --explain`."""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence

from ronde.missions.taskfile import Task
from ronde.supervisor.goal import Goal

WAITING = ("formulated", "selected", "expanded", "committed")  # before dispatched


def task_label(task: Task) -> str:
    """A task as explanations name it: "t2 be-at door-a", "t3 signal intruder east-wing"."""
    words = [task.id, str(task.kind), task.event, task.place or task.region]
    return " ".join(word for word in words if word)


def explain(
    goals: Sequence[Goal],
    hold_backs: Mapping[str, Sequence[str]],
    labels: Mapping[str, str],
    dispatched: Collection[str],
) -> list[str]:
    """A line for each goal not dispatched: still waiting, with what holds it back, or
    ended without ever being dispatched, with why. `labels` names tasks by id,
    `dispatched` holds the ids of the goals that ever were."""
    lines = []
    for goal in goals:
        name = f"{goal.id} ({labels.get(goal.task, goal.task)})"
        if goal.status in WAITING:
            conditions = hold_backs.get(goal.id)
            if conditions:
                lines.append(f"{name}: held back: {'; '.join(conditions)}")
            else:
                lines.append(f"{name}: {goal.status}, nothing recorded holding it back")
        elif goal.id not in dispatched:
            lines.append(f"{name}: not dispatched: {goal.reason or goal.status}")
    return lines
