"""Checks of a user's parameters (a behaviour's, the motion options'), made where they are
given: a ValueError names the parameter and what was expected."""

from __future__ import annotations

import math


def check_rate(name: str, value: float, limit: float, unit: str) -> float:
    """A user's speed or acceleration, or ValueError naming it and its range."""
    if not (math.isfinite(value) and 0 < value <= limit):
        raise ValueError(f"{name} = {value!r}: expected 0 < {name} <= {limit:g} {unit}")
    return value


def check_finite(name: str, value: float) -> float:
    """A user's coordinate or heading, or ValueError naming it."""
    if not math.isfinite(value):
        raise ValueError(f"{name} = {value!r}: expected a finite number")
    return value


def check_positive(name: str, value: float, unit: str) -> float:
    """A user's length or duration, or ValueError naming it."""
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{name} = {value!r}: expected a positive number of {unit}")
    return value
