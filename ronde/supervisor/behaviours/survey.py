"""A place's surveillance behaviour: one full turn on the spot."""

from __future__ import annotations

from ronde.motion import DEFAULT_MOTION, MotionOptions
from ronde.supervisor.behaviours.behaviour import Behaviour, Observation, Status
from ronde.supervisor.behaviours.motion import Watch
from ronde.vehicle import protocol


class Survey(Behaviour):
    """`t 360` at the motion's turn speed and acceleration, done when the turn is over; with
    `turn` False there is nothing to do and it is done from the start."""

    name = "survey"

    def __init__(self, turn: bool = True, motion: MotionOptions = DEFAULT_MOTION) -> None:
        super().__init__("surveying: one full turn" if turn else "no turn to survey")
        self.motion = motion
        if not turn:
            self.status = Status.done
        self._watch: Watch | None = None

    def update(self, obs: Observation) -> list[str]:
        if self._watch is None:
            self._watch = Watch("turn", obs.t)
            return [protocol.turn(360.0, self.motion.turn_speed, self.motion.turn_accel)]
        if self._watch.over(obs):
            self.status = Status.done
            self.reason = "surveyed: one full turn"
        return []
