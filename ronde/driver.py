"""A lockstep member that drives the vehicle through a script of text commands.

Joining the sim's lockstep makes a scripted drive reproducible: each command is sent, and
its reply received, between two ticks, so the same seed gives the same run bit for bit.
A step is one command, or several joined by `&` sent in the same tick (`m 2 & t 90`);
`after S` as the next step sends the one after it S sim seconds later, finished or not
(`m 4; after 3; stop`).
"""

from __future__ import annotations

import queue
from dataclasses import dataclass, field
from typing import Any

import msgspec

from ronde import wire
from ronde.bus import BusOptions
from ronde.node import Node
from ronde.vehicle.client import VehicleClient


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

    def on_sim_event(self, payload: bytes) -> None:
        event = wire.decode(payload, wire.SimEvent)
        if event.kind == "collision":
            self.collisions.append(event)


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
            clocks: queue.SimpleQueue[wire.Clock] = queue.SimpleQueue()
            keys = node.keys
            node.subscribe(
                keys.sim,  # one subscriber: a tick's truth comes before its clock
                {
                    keys.clock: lambda p: clocks.put(wire.decode(p, wire.Clock)),
                    keys.truth: lambda p: drive.truths.append(wire.decode(p, wire.Truth)),
                    keys.sim_events: drive.on_sim_event,
                },
            )
            node.subscribe(
                keys.pose, {keys.pose: lambda p: drive.poses.append(wire.decode(p, wire.Pose))}
            )
            if not node.join_lockstep():
                raise DriveError("stopped before the sim answered")
            try:
                self._drive(node, clocks, script, drive, step_timeout, wall_timeout)
            finally:
                node.leave_lockstep()
        return drive

    def _next_tick(
        self, node: Node, clocks: queue.SimpleQueue[wire.Clock], drive: Drive, timeout: float
    ) -> wire.Clock:
        """The newest clock tick, once the vehicle's pose and the truth of that tick are in.
        Older ones queued are skipped: a sim that ran before the driver's join took effect
        did not wait for it, and acting on its stale ticks would judge a step by poses from
        before its command."""
        while True:
            node.drain()
            try:
                clock = clocks.get_nowait()
                while not clocks.empty():
                    clock = clocks.get_nowait()
                break
            except queue.Empty:
                if not node.run_once(timeout):
                    raise DriveError(f"no clock tick from the sim within {timeout:g} s") from None
        while not (drive.poses and drive.poses[-1].t >= clock.t - 1e-9):
            if not node.run_once(timeout):
                raise DriveError(f"no pose from the vehicle within {timeout:g} s")
        drive.pose = drive.poses[-1]
        drive.truth = drive.truths[-1] if drive.truths else None
        return clock

    def _drive(
        self,
        node: Node,
        clocks: queue.SimpleQueue[wire.Clock],
        script: list[str],
        drive: Drive,
        step_timeout: float,
        wall_timeout: float,
    ) -> None:
        vehicle = VehicleClient(node)
        pending = list(script)
        current: StepResult | None = None
        settle = 0
        while not node.stopping.is_set():
            clock = self._next_tick(node, clocks, drive, wall_timeout)
            if clock.tick == 0:  # the sim gathering its members: nothing moves yet
                node.ack(0)
                continue
            pose = drive.poses[-1]
            if current is not None:
                settle = settle + 1 if _idle(pose) else 0
                finished = (
                    settle >= 3 if current.deadline is None else clock.t >= current.deadline - 1e-9
                )
                if finished:
                    current.done_at = clock.t
                    current = None
                elif clock.t - current.sent_at > step_timeout:
                    hit = [e for e in drive.collisions if e.t >= current.sent_at - 1e-9]
                    why = ""
                    if hit:
                        where = hit[0].detail
                        why = f": the robot hit {where.get('with')} at ({where.get('x'):.2f}, "
                        why += f"{where.get('y'):.2f}) and stalled"
                    raise DriveError(
                        f"{current.command!r} did not finish in {step_timeout:g} sim s{why}"
                    )
            if current is None:
                if not pending:
                    node.ack(clock.tick)
                    return
                command = pending.pop(0)
                answers = [vehicle.send(part.strip()) for part in command.split("&")]
                for answer in answers:
                    if not answer.ok:
                        raise DriveError(f"{command!r}: {answer.error}")
                replies = [msgspec.to_builtins(answer) for answer in answers]
                current = StepResult(command, replies, clock.t, drive.truth)
                if pending and pending[0].startswith("after "):
                    current.deadline = clock.t + _seconds(pending.pop(0))
                drive.steps.append(current)
                settle = 0
            node.ack(clock.tick)
