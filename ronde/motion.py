"""How the robot is driven, in one type: MotionOptions, which every behaviour moves by and
the advance planner times its moves and turns by.

Speeds and accelerations are in the text protocol's units (m/s, m/s^2 for moves, deg/s,
deg/s^2 for turns), within its limits; unless told otherwise a behaviour moves and turns as
the vehicle does (protocol.MOVE_DEFAULTS, TURN_DEFAULTS). The options are checked once,
when they are built: a ValueError names the field, its value and its range.
"""

from __future__ import annotations

from dataclasses import dataclass

from ronde.checks import check_positive, check_rate
from ronde.vehicle.protocol import MOVE_DEFAULTS, MOVE_LIMITS, TURN_DEFAULTS, TURN_LIMITS


@dataclass(frozen=True)
class MotionOptions:
    """The motion every behaviour shares; see the module docstring for units and checks."""

    speed: float = MOVE_DEFAULTS.speed  # m/s
    accel: float = MOVE_DEFAULTS.accel  # m/s^2
    turn_speed: float = TURN_DEFAULTS.speed  # deg/s
    turn_accel: float = TURN_DEFAULTS.accel  # deg/s^2
    tolerance: float = 0.15  # m: how near a point counts as reached
    refresh: float = 1.0  # s between the periodic `m` of a move in progress (§4.2)
    max_curvature: float = 1.0  # rad/m: the sharpest path a steering correction drives
    timeout: float = 30.0  # s without progress before a behaviour fails

    def __post_init__(self) -> None:
        check_rate("speed", self.speed, MOVE_LIMITS.speed, "m/s")
        check_rate("accel", self.accel, MOVE_LIMITS.accel, "m/s^2")
        check_rate("turn_speed", self.turn_speed, TURN_LIMITS.speed, "deg/s")
        check_rate("turn_accel", self.turn_accel, TURN_LIMITS.accel, "deg/s^2")
        check_positive("tolerance", self.tolerance, "metres")
        check_positive("refresh", self.refresh, "seconds")
        check_positive("max_curvature", self.max_curvature, "rad/m")
        check_positive("timeout", self.timeout, "seconds")


DEFAULT_MOTION = MotionOptions()
