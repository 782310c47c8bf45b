"""Angles in radians, wrapped to [-pi, pi) as docs/design.md §3 has them: the one angle wrap that
the vehicle, perception, the behaviours, the planner and the simulator share."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, TypeVar

if TYPE_CHECKING:
    import numpy as np

Angle = TypeVar("Angle", float, "np.ndarray")


def wrap(angle: Angle) -> Angle:
    """The angle (or each angle of an array) in [-pi, pi)."""
    return (angle + math.pi) % (2 * math.pi) - math.pi
