"""What every behaviour is (§2.1): a transformation from the vehicle's state to commands.

A behaviour is a small object with no I/O and no clock of its own. Each cycle the
supervisor hands it an Observation, the vehicle controller's *estimated* pose and motion
state, and sends on the text commands it returns; `status` and `reason` tell the event
stream what it is doing, and why it failed.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import Protocol

from ronde import wire


class Status(StrEnum):
    running = "running"
    done = "done"
    failed = "failed"


@dataclass(frozen=True)
class Observation:
    """What a behaviour sees each cycle: sim seconds, metres, radians, the twin states."""

    t: float
    x: float
    y: float
    theta: float
    v_s: float
    v_theta: float
    move_state: str  # "HOLD" | "ACCEL" | "DECCEL" | "MOVE"
    turn_state: str

    @classmethod
    def from_pose(cls, pose: wire.Pose) -> Observation:
        """The observation of a pose published on `vehicle/pose`."""
        return cls(
            t=pose.t,
            x=pose.x,
            y=pose.y,
            theta=pose.theta,
            v_s=pose.v_s,
            v_theta=pose.v_theta,
            move_state=pose.move_state,
            turn_state=pose.turn_state,
        )


class Behaviour(Protocol):
    name: str
    status: Status
    reason: str  # why it failed, or what it is doing

    def step(self, obs: Observation) -> list[str]:
        """The text commands to send this cycle, often none."""
        ...


def at(x: float, y: float) -> str:
    """A point as the event stream writes it."""
    return f"({x:.2f}, {y:.2f})"
