"""The bundled demo: the lifia-lab floor (`lab.yaml`), its night round (`lab.mission`: be at
a door, survey the east wing, signal an intruder) and the world script that sends someone
across the vision lab (`lab.world.yaml`). `ronde run` with no arguments flies them; a mission
flown or planned in the building starts at its charging dock unless told otherwise; `ronde
check`, `ronde show` and `--places` default to the building."""

from __future__ import annotations

from collections.abc import Iterable
from importlib.resources import files
from pathlib import Path

DEMO_BUILDING: Path = Path(str(files("ronde.demo") / "lab.yaml")).resolve()
DEMO_MISSION: Path = DEMO_BUILDING.with_name("lab.mission")
DEMO_WORLD: Path = DEMO_BUILDING.with_name("lab.world.yaml")
DEMO_START = "dock"


def default_start(places: Path, names: Iterable[str]) -> str:
    """Where a mission in the building at `places`, whose places are `names`, starts when
    none is named: the dock of the demo building, else the building's first place."""
    if places.resolve() == DEMO_BUILDING:
        return DEMO_START
    return next(iter(names))
