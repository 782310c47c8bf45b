"""Waiting: stopped, doing nothing, until a time."""

from __future__ import annotations

from ronde.supervisor.behaviours.behaviour import Observation, Status
from ronde.supervisor.behaviours.checks import check_finite
from ronde.vehicle import protocol


class Wait:
    """Send `stop` once, then nothing until sim time `until`; done then."""

    name = "wait"

    def __init__(self, until: float) -> None:
        self.until = check_finite("until", until)
        self.status = Status.running
        self.reason = f"waiting until t = {until:g} s"
        self._started = False

    def step(self, obs: Observation) -> list[str]:
        if self.status is not Status.running:
            return []
        commands = [] if self._started else [protocol.stop()]
        self._started = True
        if obs.t >= self.until:
            self.status = Status.done
            self.reason = f"waited until t = {self.until:g} s"
        return commands
