"""A run judged again from its recording alone (`ronde report FILE.mcap`): the description
it carries (`run.json`, ronde.runfile) gives the building, the seed and each robot's start
and mission; its traffic gives each robot's log, read as the run read it; the verdicts, the
report and the picture follow as they did for the run. What only the run process knew (how
long it took, its processes' exit codes, what stopped it) is not in the recording: the
wall time is None, and it stopped because every mission finished or the recording ended."""

from __future__ import annotations

from itertools import pairwise
from pathlib import Path, PurePath

from ronde import wire
from ronde.missions.taskfile import parse_mission
from ronde.places.load import parse_network
from ronde.recorder import NEW_RUN
from ronde.recording import read_attachments
from ronde.run import RobotRun, RunResult, RunSpec, read_logs
from ronde.runfile import NAME

MAX_DESCRIPTION = 4 * 1024 * 1024  # bytes: a building and missions at their files' limits


class NotARun(ValueError):
    """A recording that cannot be judged again: it carries no (or no single) run."""


def description(path: Path) -> wire.RunDescription:
    """The description of the run a recording holds."""
    found = {a.data for a in read_attachments(path) if PurePath(a.name).name == NAME}
    if not found:
        raise NotARun(
            f"{path}: carries no {NAME}: record a `ronde run` (its run.mcap, or `ronde record` "
            "while it flies) to judge it again"
        )
    if len(found) > 1:
        raise NotARun(f"{path}: holds {len(found)} runs: judge one run's recording at a time")
    try:
        return wire.decode(found.pop(), wire.RunDescription, limit=MAX_DESCRIPTION)
    except wire.WireError as exc:
        raise NotARun(f"{path}: {NAME}: {exc}") from None


def described(path: Path, out: Path) -> RunSpec:
    """What the run a recording holds flew, its files to go in `out`."""
    told = description(path)
    network = parse_network(told.places.text, told.places.file)
    robots = tuple(
        RobotRun(
            robot.name,
            robot.start,
            parse_mission(robot.mission.text, robot.mission.file, network),
            Path(robot.mission.file),
        )
        for robot in told.robots
    )
    return RunSpec(
        places=Path(told.places.file),
        network=network,
        robots=robots,
        out=out,
        seed=told.seed,
        world=Path(told.world.file) if told.world is not None else None,
    )


def rebuild(path: Path, out: Path) -> RunResult:
    """The run a recording holds, as `ronde run` left it, its files to go in `out`."""
    spec = described(path, out)
    robots = spec.robots
    logs = read_logs(path, [robot.name for robot in robots])
    for name, log in logs.items():
        if any(b.t < a.t - NEW_RUN for a, b in pairwise(log.truths)):
            raise NotARun(f"{path}: {name}'s sim time goes back: it holds several runs")
    finished = all(log.finished for log in logs.values())
    stopped_by = "finished" if finished else "recording ended"
    return RunResult(spec, logs, None, {}, stopped_by)
