"""The vehicle's text commands as behaviours send them (§4.2, DESIGN §2).

Every command a behaviour emits is written here, inside the protocol's limits:
|d| <= 100 m or 3600 deg, 0 < v <= 1.5 m/s or 180 deg/s, 0 < a <= 2 m/s^2 or 360 deg/s^2.
A longer distance is clipped (the behaviour's periodic refresh covers the rest), and a
speed or acceleration a behaviour computed is kept within the limits; those a user gives
are checked where the behaviour is built.
"""

from __future__ import annotations

import math

MAX_DISTANCE = 100.0  # m
MAX_SPEED = 1.5  # m/s
MAX_ACCEL = 2.0  # m/s^2
MAX_ANGLE = 3600.0  # deg
MAX_TURN_SPEED = 180.0  # deg/s
MAX_TURN_ACCEL = 360.0  # deg/s^2
MIN_RATE = 0.001  # the smallest speed or acceleration three decimals can write

STOP = "stop"


def move(d: float, speed: float, accel: float) -> str:
    """`m d, v, a`: move at most d metres (negative backwards) at v m/s, ramping at a m/s^2."""
    return _motion("m", d, MAX_DISTANCE, speed, MAX_SPEED, accel, MAX_ACCEL)


def turn(angle: float, speed: float, accel: float) -> str:
    """`t d, v, a`: turn at most d degrees (positive counter-clockwise) at v deg/s, a deg/s^2."""
    return _motion("t", angle, MAX_ANGLE, speed, MAX_TURN_SPEED, accel, MAX_TURN_ACCEL)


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


def _motion(
    word: str, d: float, d_max: float, v: float, v_max: float, a: float, a_max: float
) -> str:
    d = min(max(d, -d_max), d_max)
    v = min(max(v, MIN_RATE), v_max)
    a = min(max(a, MIN_RATE), a_max)
    return f"{word} {d:.3f}, {v:.3f}, {a:.3f}"
