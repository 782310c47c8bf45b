"""A lockstep member that drives the vehicle through a script of text commands.

Joining the sim's lockstep makes a scripted drive reproducible: the driver gets a batch
every tick (the vehicle's estimate, the truth, the sim's events), its commands go in its
acknowledgement and take effect before the vehicle's next cycle, and their replies come
in the next batch, so the same seed gives the same run bit for bit. A step is one
command, or several joined by `&` sent in the same tick (`m 2 & t 90`); `after S` as the
next step sends the one after it S sim seconds later, finished or not
(`m 4; after 3; stop`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import msgspec

from ronde import wire
from ronde.bus import BusOptions
from ronde.node import Node


class DriveError(Exception):
    """The drive could not go on: no vehicle, a refused command, a step that never ends."""


@dataclass
class StepResult:
    command: str
    replies: list[dict[str, Any]]
    sent_at: float
    truth_at_send: wire.Truth | None = None
    deadline: float | None = None
    done_at: float | None = None


@dataclass
class Drive:
    """What a scripted drive leaves: each step's reply and the final pose and truth."""

    steps: list[StepResult] = field(default_factory=list)
    pose: wire.Pose | None = None
    truth: wire.Truth | None = None
    poses: list[wire.Pose] = field(default_factory=list)
    truths: list[wire.Truth] = field(default_factory=list)
    collisions: list[wire.SimEvent] = field(default_factory=list)


def _seconds(step: str) -> float:
    """The S of an `after S` step."""
    try:
        seconds = float(step.removeprefix("after "))
    except ValueError:
        raise DriveError(f"{step!r}: expected 'after SECONDS'") from None
    if not (0 <= seconds < 1e6):
        raise DriveError(f"{step!r}: expected 0 <= SECONDS < 1e6")
    return seconds


def _idle(pose: wire.Pose) -> bool:
    return (
        pose.move_state == "HOLD"
        and pose.turn_state == "HOLD"
        and abs(pose.v_s) < 1e-3
        and abs(pose.v_theta) < 1e-3
    )


class ScriptDriver:
    """Runs a list of vehicle commands, each to completion, in lockstep with the sim."""

    def __init__(self, options: BusOptions, robot: str = "r1", name: str = "driver") -> None:
        self.options = options
        self.robot = robot
        self.name = name

    def run(
        self, script: list[str], step_timeout: float = 120.0, wall_timeout: float = 60.0
    ) -> Drive:
        """Drive `script`; a step taking more than `step_timeout` sim s is a DriveError."""
        drive = Drive()
        with Node(self.name, self.robot, self.options) as node:
            if not node.join_lockstep(wants=("pose", "truth", "events")):
                raise DriveError("stopped before the sim answered")
            try:
                self._drive(node, script, drive, step_timeout, wall_timeout)
            finally:
                node.leave_lockstep()
        return drive

    def _next(self, node: Node, drive: Drive, timeout: float) -> wire.Batch:
        """The next batch, its pose, truth and events taken into the drive."""
        deadline = time.monotonic() + timeout
        while not node.batches:
            if node.stopping.is_set():
                raise DriveError("stopped")
            if time.monotonic() > deadline:
                raise DriveError(f"no batch from the sim within {timeout:g} s")
            node.run_once(0.05)
        batch = node.batches.popleft()
        if not batch.poses or batch.truth is None:
            raise DriveError(f"the sim's batch of tick {batch.tick} has no pose or truth")
        drive.poses += batch.poses
        drive.truths.append(batch.truth)
        drive.collisions += [e for e in batch.events if e.kind == "collision"]
        drive.pose, drive.truth = batch.poses[-1], batch.truth
        return batch

    def _drive(
        self,
        node: Node,
        script: list[str],
        drive: Drive,
        step_timeout: float,
        wall_timeout: float,
    ) -> None:
        pending = list(script)
        current: StepResult | None = None
        settle = 0
        while not node.stopping.is_set():
            batch = self._next(node, drive, wall_timeout)
            if current is not None and batch.replies:
                current.replies = [msgspec.to_builtins(r) for r in batch.replies]
                for reply in batch.replies:
                    if not reply.ok:
                        raise DriveError(f"{current.command!r}: {reply.error}")
            pose, commands = drive.poses[-1], []
            if current is not None and current.replies:
                settle = settle + 1 if _idle(pose) else 0
                finished = (
                    settle >= 3 if current.deadline is None else batch.t >= current.deadline - 1e-9
                )
                if finished:
                    current.done_at = batch.t
                    current = None
                elif batch.t - current.sent_at > step_timeout:
                    raise DriveError(self._stalled(current, drive, step_timeout))
            if current is None:
                if not pending:
                    return  # leaving answers for its last batch
                command = pending.pop(0)
                commands = [part.strip() for part in command.split("&")]
                current = StepResult(command, [], batch.t, drive.truth)
                if pending and pending[0].startswith("after "):
                    current.deadline = batch.t + _seconds(pending.pop(0))
                drive.steps.append(current)
                settle = 0
            node.ack(batch.tick, commands=commands)

    @staticmethod
    def _stalled(current: StepResult, drive: Drive, step_timeout: float) -> str:
        hit = [e for e in drive.collisions if e.t >= current.sent_at - 1e-9]
        why = ""
        if hit:
            where = hit[0].detail
            why = f": the robot hit {where.get('with')} at ({where.get('x'):.2f}, "
            why += f"{where.get('y'):.2f}) and stalled"
        return f"{current.command!r} did not finish in {step_timeout:g} sim s{why}"
