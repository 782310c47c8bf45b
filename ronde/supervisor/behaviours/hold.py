"""Holding a place until a time: stop there, and go back whenever pushed off it."""

from __future__ import annotations

import math
from dataclasses import replace

from ronde.checks import check_finite, check_positive
from ronde.motion import DEFAULT_MOTION, MotionOptions
from ronde.supervisor.behaviours.behaviour import Behaviour, Observation, Status, at
from ronde.supervisor.behaviours.go_to import GoTo
from ronde.supervisor.behaviours.wait import Wait

RETURN_TOLERANCE = 0.15  # m, or half the radius when that is smaller


class Hold(Behaviour):
    """Stay within `radius` of (x, y) until sim time `until`; done then.

    Sends `stop` once at the start; when the estimated pose drifts outside the radius a
    GoTo driven by `motion` (to within RETURN_TOLERANCE, or half the radius when that is
    smaller) brings the robot back. Fails when that GoTo fails. A hold that `rests` (the
    wait at a place before its window) is `resting` while not going back: the supervisor
    then steps it only when woken (a percept, its timers), not every cycle.
    """

    name = "hold"

    def __init__(
        self,
        x: float,
        y: float,
        radius: float,
        until: float,
        motion: MotionOptions = DEFAULT_MOTION,
        rests: bool = False,
    ) -> None:
        self.x = check_finite("x", x)
        self.y = check_finite("y", y)
        self.radius = check_positive("radius", radius, "metres")
        self.until = check_finite("until", until)
        self._return = replace(motion, tolerance=min(RETURN_TOLERANCE, radius / 2))
        super().__init__(f"holding {at(x, y)} until t = {until:g} s")
        self._waiting = Wait(self.until)  # the stop at the start, and the end of the hold
        self._going: GoTo | None = None
        self.rests = rests

    @property
    def resting(self) -> bool:
        """Whether it needs no step before it is woken: it rests and is not going back."""
        return self.rests and self._going is None

    def update(self, obs: Observation) -> list[str]:
        commands = self._waiting.step(obs)
        if self._waiting.status is Status.done:
            self.status = Status.done
            self.reason = f"held {at(self.x, self.y)} until t = {self.until:g} s"
            return commands if self._going is None else self._going.stop(self.reason)
        if self._going is None and math.hypot(self.x - obs.x, self.y - obs.y) > self.radius:
            self._going = GoTo(self.x, self.y, self._return)
        if self._going is not None:
            commands += self._going.step(obs)
            self.reason = f"returning to {at(self.x, self.y)}: {self._going.reason}"
            if self._going.status is Status.failed:
                self.status = Status.failed
            elif self._going.status is Status.done:
                self._going = None
                self.reason = f"holding {at(self.x, self.y)} until t = {self.until:g} s"
        return commands
