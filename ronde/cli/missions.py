"""`ronde plan`: a mission decomposed into subgoals before it is run (paper §2.2)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from ronde.cli import app, errors, options

if TYPE_CHECKING:
    from ronde.missions.planner import Plan, Subgoal
    from ronde.missions.taskfile import Mission

INFEASIBLE = 2
ROUTE_SHOWN = 3  # a route of more places is shown by its ends and its length


@app.command()
def plan(
    mission: Annotated[Path, typer.Argument(help="Task file, one task per line.")],
    places: options.Places = None,
    start: options.MissionStart = None,
) -> None:
    """Plan a mission: its subgoals, times of arrival, distance and duration; exit 2 with
    every reason when it cannot be done on time."""
    from ronde.missions.planner import Infeasible, plan_mission
    from ronde.missions.taskfile import load_mission
    from ronde.places.graph import build_graph

    building = options.network(places)
    tasks = load_mission(mission, building)
    start = options.mission_start(places, building, start)
    try:
        result = plan_mission(tasks, building, build_graph(building), start)
    except Infeasible as exc:
        for reason in exc.reasons:
            errors.print(f"[red]infeasible[/red]: {escape(f'{mission}: {reason}')}")
        raise typer.Exit(INFEASIBLE) from None
    _print_plan(tasks, result, building.name)


def _print_plan(mission: Mission, plan: Plan, building: str) -> None:
    from ronde.missions.times import format_time

    out = Console(highlight=False)
    out.print(
        f"plan of {escape(mission.file)} in {escape(building)}, from {escape(plan.start_place)}"
    )
    for task in mission.tasks:
        out.print(f"  {task.id}  {escape(task.text.split('#', 1)[0].strip())}")
    table = Table()
    for column in ("#", "task", "subgoal", "places", "start", "end"):
        table.add_column(column, no_wrap=column != "places")
    table.add_column("distance", justify="right", no_wrap=True)
    for number, subgoal in enumerate(plan.subgoals, start=1):
        table.add_row(
            str(number),
            escape(subgoal.task),
            subgoal.kind.value,
            escape(_places(subgoal)),
            format_time(subgoal.start),
            format_time(subgoal.end),
            f"{subgoal.distance:.1f} m" if subgoal.distance else "",
        )
    out.print(table)
    out.print(f"total: {plan.distance:.1f} m in {format_time(plan.duration)}")


def _places(subgoal: Subgoal) -> str:
    """A subgoal's places: a route by its ends when long, a watch by its region."""
    from ronde.missions.planner import SubgoalKind

    places = subgoal.places
    if subgoal.kind is SubgoalKind.watch:
        return f"{subgoal.region} ({len(places)} places)"
    if len(places) > ROUTE_SHOWN:
        return f"{places[0]} → … → {places[-1]} ({len(places)} places)"
    return " → ".join(places)
