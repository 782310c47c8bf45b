"""The bundled demo: the lifia-lab floor (`lab.yaml`), its night round (`lab.mission`: be at
a door, survey the east wing, signal an intruder) and the world script that sends someone
across the vision lab (`lab.world.yaml`). `ronde run` with no arguments flies them from the
charging dock; `ronde check`, `ronde show` and `--places` default to the building."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

DEMO_BUILDING: Path = Path(str(files("ronde.demo") / "lab.yaml")).resolve()
DEMO_MISSION: Path = DEMO_BUILDING.with_name("lab.mission")
DEMO_WORLD: Path = DEMO_BUILDING.with_name("lab.world.yaml")
DEMO_START = "dock"
