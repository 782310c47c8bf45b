"""Turning on the spot to a heading: stop if moving, then `t` by the heading error."""

from __future__ import annotations

import math

from ronde.angles import wrap
from ronde.checks import check_finite
from ronde.motion import DEFAULT_MOTION, MotionOptions
from ronde.supervisor.behaviours.behaviour import Behaviour, Observation, Status
from ronde.supervisor.behaviours.motion import Watch, moving, stopped
from ronde.vehicle import protocol

TOLERANCE = math.radians(2.0)


class TurnTo(Behaviour):
    """Face `heading` (radians) turning at the motion's turn speed and acceleration: done
    when within TOLERANCE of it and still.

    A turn that ends short is followed by another, so this ends only when the vehicle's
    estimate says the heading is reached; the caller bounds how long it may take.
    """

    name = "turn-to"

    def __init__(
        self,
        heading: float,
        motion: MotionOptions = DEFAULT_MOTION,
    ) -> None:
        self.heading = wrap(check_finite("heading", heading))
        self.motion = motion
        super().__init__(f"turning to {math.degrees(self.heading):.0f}°")
        self._watch: Watch | None = None

    def update(self, obs: Observation) -> list[str]:
        if self._watch is not None:
            if not self._watch.over(obs):
                return []
            self._watch = None
        error = wrap(self.heading - obs.theta)
        if abs(error) <= TOLERANCE and stopped(obs):
            self.status = Status.done
            self.reason = f"facing {math.degrees(self.heading):.0f}°"
            return []
        if moving(obs):
            self._watch = Watch("move", obs.t)
            self.reason = "stopping before turning on the spot"
            return [protocol.stop()]
        self._watch = Watch("turn", obs.t)
        self.reason = f"turning {math.degrees(error):.0f}° to {math.degrees(self.heading):.0f}°"
        return [protocol.turn(math.degrees(error), self.motion.turn_speed, self.motion.turn_accel)]
