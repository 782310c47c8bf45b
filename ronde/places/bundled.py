"""Buildings shipped with ronde: the demo floor that `ronde run` and `ronde show` use by default."""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

DEMO_BUILDING: Path = Path(str(files("ronde.places") / "buildings" / "lab.yaml")).resolve()
DEMO_MISSION: Path = DEMO_BUILDING.with_name("lab.mission")
DEMO_WORLD: Path = DEMO_BUILDING.with_name("lab.world.yaml")
DEMO_START = "dock"
