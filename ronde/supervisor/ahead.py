"""Looking ahead before driving on (§2.4): what the supervisor asks perception while a
route behaviour drives, and what the answer leaves the behaviour.

Each cycle it asks the interface procedure `perception/free` (wire.FreeDistanceQuery) how
far is free along the robot's heading, from its estimated pose, for a corridor as wide as
its body and SIDE_MARGIN each side, counting only obstacles (model segments that no map
surface explains: the routes are drivable between the map's walls). The robot's `room` is
that distance less its front and STOP_MARGIN: a behaviour drives no further than its room,
and no faster than it can stop within it after LATENCY (`stopping_speed`).

In lockstep the answer must not depend on how fast the processes ran: the question names
the sim time of the tick the supervisor acts on (`at`), and perception answers from its
model of its latest cycle at or before then, waiting until it has got there. The sim sent
perception that cycle's batch by that tick, before this supervisor's acknowledgement holds
it up, so perception gets there without waiting for the supervisor.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from ronde import wire
from ronde.robot import RobotConfig

if TYPE_CHECKING:
    from ronde.supervisor.behaviours.behaviour import Observation

SIDE_MARGIN = 0.1  # m each side of the body that an obstacle is looked for
STOP_MARGIN = 0.3  # m between the body's front and the obstacle it stands short of
REACH = 4.0  # m looked ahead: stopping from top speed with room to spare
LATENCY = 0.4  # s from the model's time to a command taking effect and the next look:
# the model's age (a tick), the command's lag (two), a behaviour cycle (two)


def query(obs: Observation, robot: RobotConfig, at: float | None) -> wire.FreeDistanceQuery:
    """The question for perception: free distance ahead of the estimated pose `obs`, from
    its model as it was at sim time `at` (None: its latest)."""
    return wire.FreeDistanceQuery(
        x=obs.x,
        y=obs.y,
        theta=obs.theta,
        width=robot.width + 2 * SIDE_MARGIN,
        reach=REACH,
        obstacles_only=True,
        at=at,
    )


def room(answer: wire.FreeDistance, robot: RobotConfig) -> float:
    """How far the robot may drive on: the free distance from its wheel axis, less its
    front and STOP_MARGIN (negative: it is already closer than that)."""
    return answer.distance - (robot.length - robot.rear_overhang) - STOP_MARGIN


def stopping_speed(room: float, accel: float) -> float:
    """The fastest speed from which the robot stops within `room` (m) braking at `accel`
    (m/s^2) after LATENCY s at that speed: v LATENCY + v^2 / 2a = room."""
    if room <= 0.0:
        return 0.0
    return accel * (math.sqrt(LATENCY**2 + 2 * room / accel) - LATENCY)
