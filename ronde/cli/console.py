"""What `run`, `scenario` and `replay` print while a run goes: the events a user acts on, and
one progress display on sim time.

Three levels. `normal` prints alarms, percepts, replans, route costs, refusals and failures,
doors, collisions, intruders coming and going, and the mission's end, each as `ronde watch`
words it; `verbose` adds the plan, every goal's lifecycle (`status=` changes) and the rules'
own lines; `quiet` prints none of them (the verdicts come after, whatever the level). The
progress display (sim time, the share of the mission done, each robot's current task and
next deadline) shows on a terminal only, and never when quiet: a console that is no
terminal gets the lines alone, with no control characters.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn
from rich.text import Text

from ronde import wire
from ronde.cli.options import Level
from ronde.missions.times import format_time
from ronde.watch import Palette, clock, describe, read

if TYPE_CHECKING:
    from ronde.missions.taskfile import Mission, Task

TOLD = (
    "supervisor/events",
    "supervisor/alarms",
    "supervisor/plan",
    "perception/events",
    "sim/events",
    "vehicle/events",
)
REDRAW = 0.1  # wall s between two redraws of the progress display
VERBOSE_ONLY = {"goal", "rules"}  # supervisor event kinds told only when verbose


def told(message: wire.Message | None, level: Level) -> bool:
    """Whether a message makes a line at `level`."""
    if level is Level.quiet or message is None:
        return False
    match message:
        case wire.SupervisorEvent(kind=kind) if kind in VERBOSE_ONLY:
            return level is Level.verbose
        case wire.MissionPlan():
            return level is Level.verbose
    return True


@dataclass
class RobotProgress:
    """What the display says of one robot: its tasks, the one it works on."""

    tasks: dict[str, Task]
    current: str | None = None  # the task of the goal last dispatched
    done: set[str] = field(default_factory=set)

    def next_deadline(self, t: float) -> Task | None:
        """The unfinished task whose window ends first after t."""
        waiting = [
            task for task in self.tasks.values() if task.id not in self.done and task.window.end > t
        ]
        return min(waiting, key=lambda task: task.window.end, default=None)


class RunConsole:
    """The lines and the progress display of a run whose robots fly `missions`."""

    def __init__(self, console: Console, level: Level, missions: dict[str, Mission]) -> None:
        self.console = console
        self.level = level
        self.robots = {
            name: RobotProgress({task.id: task for task in mission.tasks})
            for name, mission in missions.items()
        }
        self.palette = Palette()
        self._progress: Progress | None = None
        self._bar = 0
        self._t = 0.0
        self._drawn = -math.inf  # the monotonic time of the last redraw

    def __enter__(self) -> RunConsole:
        if self.console.is_terminal and self.level is not Level.quiet:
            self._progress = Progress(
                TextColumn("[bold]sim[/bold] {task.fields[t]}"),
                BarColumn(),
                TextColumn("{task.percentage:>3.0f}%"),
                TextColumn("{task.fields[tasks]}"),
                console=self.console,
                transient=True,
                auto_refresh=False,  # no refresh thread: a run forks its nodes from here
            )
            self._progress.__enter__()
            self._bar = self._progress.add_task("run", total=1.0, t=format_time(0.0), tasks="")
        return self

    def __exit__(self, *exc: object) -> None:
        if self._progress is not None:
            self._progress.__exit__(None, None, None)
            self._progress = None

    def heard(self, key: str, payload: bytes) -> None:
        """A message of the run: followed, and told if its level says so (a message on a
        topic of none of TOLD is neither)."""
        if key.split("/", 2)[-1] not in TOLD:
            return
        sample = read(key, payload)
        robot = self.robots.get(sample.key.robot or "")
        message = sample.message
        if robot is not None and isinstance(message, wire.SupervisorEvent):
            self._follow(robot, message)
        if not told(message, self.level):
            return
        said = describe(sample)
        if said is None:
            return
        text, style = said
        line = Text(clock(sample.t) + " ")
        if len(self.robots) > 1 or sample.key.robot not in self.robots:
            line.append(f"{sample.key.robot} ", style=self.palette.robot(sample.key.robot))
        line.append(text, style=style)
        self.console.print(line, soft_wrap=True)

    @staticmethod
    def _follow(robot: RobotProgress, event: wire.SupervisorEvent) -> None:
        status = event.detail.get("status")
        if event.kind == "goal" and event.task in robot.tasks:
            if status == "dispatched":
                robot.current = event.task
            elif status in ("done", "failed") and event.detail.get("kind") != "watch":
                robot.done.add(event.task)

    def progress(self, t: float, end: float) -> None:
        """The sim time has come to t of the run's `end`: the display redrawn."""
        self._t = max(self._t, t)
        if self._progress is None or time.monotonic() < self._drawn + REDRAW:
            return
        self._drawn = time.monotonic()
        tasks = "  ".join(self._robot_line(name, robot) for name, robot in self.robots.items())
        self._progress.update(
            self._bar,
            completed=min(self._t / end, 1.0) if end > 0 else 0.0,
            t=format_time(self._t),
            tasks=tasks,
            refresh=True,
        )

    def _robot_line(self, name: str, robot: RobotProgress) -> str:
        parts = [name] if len(self.robots) > 1 else []
        current = robot.tasks.get(robot.current or "")
        if current is not None:
            parts.append(f"{current.id} {current.kind.value}")
        due = robot.next_deadline(self._t)
        if due is not None:
            parts.append(f"next deadline {due.id} {format_time(due.window.end)}")
        return " · ".join(parts)
