"""The `supervisor` node: the rule base and its behaviours on the bus, in lockstep.

Each tick, once the vehicle's pose of that tick is in, the core steps; its vehicle
commands are sent (and answered) before the tick is acknowledged, so a run is
reproducible; one the vehicle refuses, or does not answer, is told as a `command-refused`
event. On its first tick it announces its mission's plan on `supervisor/plan`. Perception
events become percepts; goal changes go out on `supervisor/events`, alarms on
`supervisor/alarms`. The `supervisor/mission` queryable answers `status` with every goal
and, for those not dispatched, what held them back, and takes `cancel` (the whole mission)
or `cancel TASK`.
"""

from __future__ import annotations

import dataclasses
import math

import msgspec

from ronde import wire
from ronde.diagnostics import InvalidInput, did_you_mean
from ronde.missions.planner import Plan
from ronde.node import Node
from ronde.supervisor.behaviours import Observation
from ronde.supervisor.core import SupervisorCore
from ronde.vehicle import protocol
from ronde.vehicle.client import VehicleClient

START_SIGMA = (0.01, 0.01, math.radians(1.0))  # how well the robot was put on its start place
EVERY = 2  # ticks: the behaviour cycle is 160 ms (DESIGN §1: behaviours 80-200 ms)
SHOWN = 80  # characters of a bad request quoted back


class SupervisorNode:
    """Runs a SupervisorCore on the bus."""

    def __init__(self, node: Node, core: SupervisorCore, start: tuple[float, float, float]) -> None:
        self.node = node
        self.core = core
        self.start = start
        self.pose: wire.Pose | None = None
        self.clocks: list[wire.Clock] = []
        self.finished_told = False
        self.placed = False
        self.vehicle = VehicleClient(node)
        keys = node.keys
        node.subscribe(keys.clock, {keys.clock: self._on_clock})
        node.subscribe(keys.pose, {keys.pose: self._on_pose})
        node.subscribe(keys.perception_events, {keys.perception_events: self._on_percept})
        node.queryable(keys.mission, self._on_mission)

    def _on_clock(self, payload: bytes) -> None:
        self.clocks.append(wire.decode(payload, wire.Clock))

    def _on_pose(self, payload: bytes) -> None:
        self.pose = wire.decode(payload, wire.Pose)

    def _on_percept(self, payload: bytes) -> None:
        event = wire.decode(payload, wire.PerceptionEvent)
        self.core.percept(event.kind, event.x, event.y, event.t)

    def _on_mission(self, payload: bytes) -> bytes:
        """`status`, or `cancel [TASK]` (carried out by the node's loop, before its next
        step); answered from the zenoh thread."""
        text = payload.decode("utf-8", "replace")
        words = text.split()
        if words == ["status"]:
            goals = [dataclasses.asdict(goal) for goal in self.core.goals()]
            explained = self.core.explain()
            t = self.pose.t if self.pose is not None else 0.0
            status = {"t": t, "finished": self.core.finished, "goals": goals}
            status["explain"] = explained
            return msgspec.json.encode({"ok": True, **status})
        if words[:1] == ["cancel"] and len(words) <= 2:
            task = words[1] if len(words) == 2 else None
            tasks = self.core.tasks
            if task is not None and task not in tasks:
                hint = did_you_mean(task, tasks)
                error = f"cancel: no task {task[:SHOWN]!r} in the mission{hint}"
                return msgspec.json.encode({"ok": False, "error": error})
            self.node.work.put((self.node.keys.mission, lambda _: self._cancel(task), b""))
            cancelled = tasks if task is None else [task]
            return msgspec.json.encode({"ok": True, "command": "cancel", "tasks": cancelled})
        error = f"expected 'status', 'cancel' or 'cancel TASK', got {text[:SHOWN]!r}"
        return msgspec.json.encode({"ok": False, "error": error})

    def _cancel(self, task: str | None) -> None:
        t = self.pose.t if self.pose is not None else 0.0
        for cancelled in self.core.cancel(task):
            self._event(wire.SupervisorEvent(t=t, kind="cancelled", task=cancelled))

    def _send(self, command: str, t: float) -> None:
        answer = self.vehicle.send(command)
        if not answer.ok:
            detail = {"command": command, "error": answer.error}
            self._event(wire.SupervisorEvent(t=t, kind="command-refused", detail=detail))

    def _event(self, event: wire.SupervisorEvent) -> None:
        self.node.put(self.node.keys.supervisor_events, event)

    def _tick(self, clock: wire.Clock) -> bool:
        """Step the core on this tick's pose; False while that pose has not arrived."""
        if clock.tick % EVERY:
            return True
        pose = self.pose
        if pose is None or pose.t < clock.t - 1e-9:
            return False
        if clock.tick == 0 and not self.placed:
            self._place(clock.t)
        if clock.tick > 0:
            try:
                out = self.core.step(Observation.from_pose(pose))
            except InvalidInput as exc:
                detail = {"error": str(exc)}
                self._event(wire.SupervisorEvent(t=clock.t, kind="rules-failed", detail=detail))
                self.node.stopping.set()
                return True
            for command in out.commands:
                self._send(command, clock.t)
            for event in out.events:
                self._event(event)
            for alarm in out.alarms:
                self.node.put(self.node.keys.alarms, alarm)
            if self.core.finished and not self.finished_told:
                self.finished_told = True
                self._event(wire.SupervisorEvent(t=clock.t, kind="mission-finished"))
        self.node.ack(clock.tick)
        return True

    def _place(self, t: float) -> None:
        """Announce the plan, and tell the vehicle where it was put: the start place, known
        to START_SIGMA."""
        self.node.put(self.node.keys.plan, plan_message(self.core.plan, t))
        x, y, theta = self.start
        cov = [[START_SIGMA[i] ** 2 if i == j else 0.0 for j in range(3)] for i in range(3)]
        self._send(protocol.reset_pos((x, y, theta), cov), t)
        self.placed = True

    def run(self) -> None:
        if not self.node.join_lockstep(every=EVERY):
            return
        try:
            while not self.node.stopping.is_set():
                if self.clocks and self._tick(self.clocks[0]):
                    self.clocks.pop(0)
                    continue
                self.node.run_once(0.05)
        finally:
            self.node.leave_lockstep()


def plan_message(plan: Plan, t: float) -> wire.MissionPlan:
    """A plan as the supervisor announces it on `supervisor/plan`: the planner's own fields,
    its subgoals' kinds as text."""
    return msgspec.convert({**dataclasses.asdict(plan), "t": t}, wire.MissionPlan)
