"""What every behaviour is (§2.1): a transformation from the vehicle's state to commands.

A behaviour is a small object with no I/O and no clock of its own. Each cycle the
supervisor hands it an Observation, the vehicle controller's *estimated* pose and motion
state, and sends on the text commands it returns; `status` and `reason` tell the event
stream what it is doing, and why it failed.

Every behaviour has the one lifecycle py_trees gives its behaviours: `step` each cycle,
which on the first cycle `start`s it (py_trees' initialise) and then, while it runs,
`update`s it; once it is done or failed a step does nothing. `stop` ends it early, failed,
and gives the commands that leave the vehicle still.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum
from functools import cached_property
from typing import ClassVar

from ronde import wire
from ronde.vehicle import protocol


class Status(StrEnum):
    running = "running"
    done = "done"
    failed = "failed"


@dataclass(frozen=True)
class Observation:
    """What a behaviour sees each cycle: sim seconds, metres, radians, the twin states, and
    how far the robot may drive on before an obstacle perception knows of (`room`, see
    ronde.supervisor.ahead; None when perception did not say), found by `look` when a
    behaviour first wants it (perception is asked only then, once)."""

    t: float
    x: float
    y: float
    theta: float
    v_s: float
    v_theta: float
    move_state: str  # "HOLD" | "ACCEL" | "DECCEL" | "MOVE"
    turn_state: str
    look: Callable[[Observation], float | None] | None = field(
        default=None, compare=False, repr=False
    )

    @cached_property
    def room(self) -> float | None:
        return None if self.look is None else self.look(self)

    @classmethod
    def from_pose(
        cls, pose: wire.Pose, look: Callable[[Observation], float | None] | None = None
    ) -> Observation:
        """The observation of a pose published on `vehicle/pose`, its room found by `look`."""
        return cls(
            t=pose.t,
            x=pose.x,
            y=pose.y,
            theta=pose.theta,
            v_s=pose.v_s,
            v_theta=pose.v_theta,
            move_state=pose.move_state,
            turn_state=pose.turn_state,
            look=look,
        )


class Behaviour(ABC):
    """A behaviour's lifecycle; see the module docstring. `reason` says what it is doing,
    or why it failed."""

    name: ClassVar[str]

    def __init__(self, reason: str) -> None:
        self.status = Status.running
        self.reason = reason
        self.started = False

    def step(self, obs: Observation) -> list[str]:
        """The text commands to send this cycle, often none; none once it is over."""
        if self.status is not Status.running:
            return []
        commands: list[str] = []
        if not self.started:
            self.started = True
            commands += self.start(obs)
        if self.status is Status.running:
            commands += self.update(obs)
        return commands

    def start(self, obs: Observation) -> list[str]:
        """What it does on its first cycle, before its first update: nothing by default."""
        return []

    @abstractmethod
    def update(self, obs: Observation) -> list[str]:
        """One cycle while it runs: the commands to send; sets `status` and `reason`."""

    def stop(self, reason: str) -> list[str]:
        """End it now, failed for `reason`: the commands that leave the vehicle still."""
        self.status = Status.failed
        self.reason = reason
        return [protocol.stop()]


def at(x: float, y: float) -> str:
    """A point as the event stream writes it."""
    return f"({x:.2f}, {y:.2f})"
