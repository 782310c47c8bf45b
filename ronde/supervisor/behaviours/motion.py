"""Following a commanded motion through the vehicle's reported state (§4.3).

A move or turn shows in the published pose a cycle or two after it was sent, and one too
small to leave HOLD never shows at all. A Watch therefore takes a motion as over once its
axis is back in HOLD and still, after having left HOLD or after SETTLE seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from ronde.supervisor.behaviours.behaviour import Observation

HOLD = "HOLD"
STILL_SPEED = 0.02  # m/s: slower than this counts as not moving
STILL_TURN = math.radians(2.0)  # rad/s: slower than this counts as not turning
SETTLE = 0.4  # s: longer than the vehicle takes to show a new command in its state


def moving(obs: Observation) -> bool:
    """Whether the vehicle translates or means to."""
    return obs.move_state != HOLD or abs(obs.v_s) > STILL_SPEED


def stopped(obs: Observation) -> bool:
    """Both motions held and still."""
    return not moving(obs) and obs.turn_state == HOLD and abs(obs.v_theta) <= STILL_TURN


@dataclass
class Watch:
    """A move, turn or stop sent at time `since`, followed on one axis until it is over."""

    axis: Literal["move", "turn"]
    since: float
    left_hold: bool = False

    def over(self, obs: Observation) -> bool:
        if self.axis == "move":
            state, speed, still = obs.move_state, obs.v_s, STILL_SPEED
        else:
            state, speed, still = obs.turn_state, obs.v_theta, STILL_TURN
        if state != HOLD:
            self.left_hold = True
            return False
        return abs(speed) <= still and (self.left_hold or obs.t - self.since >= SETTLE)
