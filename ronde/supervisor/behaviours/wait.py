"""Waiting: stopped, doing nothing, until a time."""

from __future__ import annotations

from ronde.checks import check_finite
from ronde.supervisor.behaviours.behaviour import Behaviour, Observation, Status
from ronde.vehicle import protocol


class Wait(Behaviour):
    """Send `stop` once, then nothing until sim time `until`; done then."""

    name = "wait"

    def __init__(self, until: float) -> None:
        self.until = check_finite("until", until)
        super().__init__(f"waiting until t = {until:g} s")

    def start(self, obs: Observation) -> list[str]:
        return [protocol.stop()]

    def update(self, obs: Observation) -> list[str]:
        if obs.t >= self.until:
            self.status = Status.done
            self.reason = f"waited until t = {self.until:g} s"
        return []
