"""A run's description, `run.json`: what `ronde run` flies, with the text of every input
(wire.RunDescription). The run writes it beside its other files, its sim attaches it to
the run's recording, and the run answers it on each robot's `run/description` for a
recorder that joins; so a recording alone can be judged again (ronde.rebuild)."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from ronde import wire

if TYPE_CHECKING:
    from ronde.run import RunSpec

NAME = "run.json"  # the file, and the recording's attachment
MEDIA_TYPE = "application/json"


def _input(path: Path) -> wire.RunInput:
    return wire.RunInput(file=str(path), text=path.read_text(encoding="utf-8"))


def describe(spec: RunSpec) -> wire.RunDescription:
    """The description of a run, its inputs read from their files."""
    robots = [
        wire.RunRobot(name=robot.name, start=robot.start, mission=_input(robot.mission_file))
        for robot in spec.robots
    ]
    world = _input(spec.world) if spec.world is not None else None
    places = _input(spec.places)
    return wire.RunDescription(places=places, seed=spec.seed, world=world, robots=robots)
