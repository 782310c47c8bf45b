"""The `supervisor` node: the rule base and its behaviours on the bus, a lockstep member.

It acts every EVERY ticks (the behaviour cycle) and its commands take effect EVERY ticks
later, so the sim runs on while it works: each batch brings the vehicle's estimate of the
tick, the perception events forwarded to it and the vehicle's answers to its last
commands; while a route behaviour drives, the node asks perception's `perception/free`
how far is free ahead, from its model as it was at the tick (ronde.supervisor.ahead), when
the behaviour first wants to know in the step (not while it turns on the spot); the
core steps on them, and the acknowledgement carries its vehicle commands,
goal changes and alarms, which also go out on `supervisor/events` and `supervisor/alarms`
for whoever watches. Its batch of tick 0 tells the vehicle where it was put and announces
the mission's plan (`supervisor/plan`). While it has a mission its acknowledgements
carry the vehicle's heartbeat (`alive`), and it asks for a batch at least every HEARTBEAT
s of sim time, so that the vehicle, which stops after 1 s without one, knows it is there.
Once the mission is finished it says so, and the sim stops. The `supervisor/mission` queryable
answers `status` with every goal and, for those not dispatched, what held them back, and
takes `cancel` (the whole mission) or `cancel TASK`; the zenoh thread hands each query to
the node's loop, which answers it between two steps.

The node tells the core when it hears perception: a percept forwarded, or a pose whose
covariance's determinant shrank since the last, a correction (ronde.supervisor.degraded).

With a journal (ronde.supervisor.journal) each step's goal changes are journaled before
its acknowledgement goes out; a supervisor started on a journal that holds its mission
resumes it (ronde.supervisor.resume) with its first batch that brings a pose, and sends no
start position: the vehicle was put there by the supervisor before it.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import sys
import time
from pathlib import Path

import msgspec

from ronde import wire
from ronde.bus import BusOptions
from ronde.diagnostics import InvalidInput, did_you_mean
from ronde.missions.planner import Plan
from ronde.node import Node
from ronde.robot import RobotConfig
from ronde.supervisor import ahead, degraded
from ronde.supervisor.behaviours import Observation
from ronde.supervisor.core import SupervisorCore
from ronde.supervisor.journal import Journal, Journaled
from ronde.vehicle import protocol

START_SIGMA = (0.01, 0.01, math.radians(1.0))  # how well the robot was put on its start place
ROBOT = RobotConfig()  # the robot the sim simulates and perception perceives
ANSWER_WAIT = 10.0  # wall s perception may take to answer (it may wait to reach the tick)
EVERY = 2  # ticks: the behaviour cycle is 160 ms (docs/design.md §1.1: behaviours 80-200 ms)
WANTS = ("pose", "percepts")
HEARTBEAT = 0.48  # sim s at most between two heartbeats (the vehicle waits 1 s)
SHOWN = 80  # characters of a bad request quoted back
JOURNAL_EVERY = 1.0  # s of sim time: the journal is told the supervisor got this far


class SupervisorNode:
    """Runs a SupervisorCore on the bus."""

    def __init__(
        self,
        node: Node,
        core: SupervisorCore,
        start: tuple[float, float, float],
        journal: Journal | None = None,
        resuming: Journaled | None = None,
    ) -> None:
        """`journal`: where the mission's goals are journaled; `resuming`: what it held of
        the mission when the node started, resumed from with the first batch that brings a
        pose."""
        self.node = node
        self.core = core
        self.start = start
        self.journal = journal
        self.resuming = resuming
        self.journaled_t = -math.inf  # the sim time last journaled
        self.pose: wire.Pose | None = None
        self.sent: list[str] = []  # the commands of the last acknowledgement
        self.finished_told = False
        self.unanswered = False  # perception stopped answering for the free distance ahead
        node.queryable(node.keys.mission, self._on_mission, on_loop=True)

    def _on_mission(self, payload: bytes) -> bytes:
        """`status`, or `cancel [TASK]` (carried out before the next step), answered from
        the node's loop, between two steps."""
        text = payload.decode("utf-8", "replace")
        words = text.split()
        if words == ["status"]:
            goals = [dataclasses.asdict(goal) for goal in self.core.goals()]
            explained = self.core.explain()
            t = self.pose.t if self.pose is not None else 0.0
            status = {"t": t, "finished": self.core.finished, "degraded": self.core.degraded}
            status["goals"] = goals
            status["explain"] = explained
            return msgspec.json.encode({"ok": True, **status})
        if words[:1] == ["cancel"] and len(words) <= 2:
            task = words[1] if len(words) == 2 else None
            tasks = self.core.tasks
            if task is not None and task not in tasks:
                hint = did_you_mean(task, tasks)
                error = f"cancel: no task {task[:SHOWN]!r} in the mission{hint}"
                return msgspec.json.encode({"ok": False, "error": error})
            self._cancel(task)
            cancelled = tasks if task is None else [task]
            return msgspec.json.encode({"ok": True, "command": "cancel", "tasks": cancelled})
        error = f"expected 'status', 'cancel' or 'cancel TASK', got {text[:SHOWN]!r}"
        return msgspec.json.encode({"ok": False, "error": error})

    def _cancel(self, task: str | None) -> None:
        t = self.pose.t if self.pose is not None else 0.0
        for cancelled in self.core.cancel(task):
            self._event(wire.SupervisorEvent(t=t, kind="cancelled", task=cancelled))

    def _event(self, event: wire.SupervisorEvent) -> None:
        self.node.put(self.node.keys.supervisor_events, event)

    def _step(self, batch: wire.Batch) -> wire.Ack:
        """One supervisor cycle on a batch: the acknowledgement that answers it."""
        events: list[wire.SupervisorEvent] = []
        for command, reply in zip(self.sent, batch.replies, strict=False):
            if not reply.ok:
                detail = {"command": command, "error": reply.error}
                events.append(
                    wire.SupervisorEvent(t=batch.t, kind="command-refused", detail=detail)
                )
        for percept in batch.percepts:
            self.core.hear_perception(percept.t)
            try:
                self.core.percept(percept.kind, percept.x, percept.y, percept.t, percept.detail)
            except ValueError as exc:
                print(f"{self.node.name}: ignored a percept: {exc}", file=sys.stderr)
        for pose in batch.poses:
            if self.pose is not None and degraded.corrected(self.pose.cov, pose.cov):
                self.core.hear_perception(pose.t)
            self.pose = pose
        if self.resuming is not None and self.pose is not None:
            obs = Observation.from_pose(self.pose)
            self.core.resume(self.resuming.goals, self.resuming.t, obs)
            self.resuming = None
        ack = wire.Ack(node=self.node.name, tick=batch.tick, events=events)
        if batch.tick == 0:
            ack.commands = [self._placement()]
            ack.plan = plan_message(self.core.plan, batch.t)
        elif self.pose is not None:
            look = functools.partial(self._room, batch) if self.core.looks_ahead else None
            obs = Observation.from_pose(self.pose, look)
            try:
                out = self.core.step(obs)
            except InvalidInput as exc:
                detail = {"error": str(exc)}
                events.append(wire.SupervisorEvent(t=batch.t, kind="rules-failed", detail=detail))
                self.node.stopping.set()
                return ack
            ack.commands, ack.alarms = out.commands, out.alarms
            ack.wake = self._wake(batch)
            events += out.events
            ack.done = self.core.finished  # on every acknowledgement: one the sim refused
            if ack.done and not self.finished_told:  # (owed to a node before) loses nothing
                self.finished_told = True
                events.append(wire.SupervisorEvent(t=batch.t, kind="mission-finished"))
        if not ack.done and not self.core.finished:
            ack.commands = [*ack.commands, protocol.alive()]
        return ack

    def _room(self, batch: wire.Batch, obs: Observation) -> float | None:
        """Ask perception how far is free ahead (ronde.supervisor.ahead), naming the time of
        this tick: perception answers from its model of its latest cycle at or before it,
        once it has got there, so the answer does not depend on how fast the processes ran,
        nor on when in the step a behaviour first wants it (perception is asked only then).
        The robot's room, or None when perception does not answer: none is there, or it
        refuses the question or takes ANSWER_WAIT wall seconds (it is not asked again)."""
        if self.unanswered:
            return None
        question = wire.encode(ahead.query(obs, ROBOT, at=batch.t))
        asked = time.monotonic()
        answers = self.node.get(self.node.keys.free, question, timeout=ANSWER_WAIT)
        if not answers:
            if time.monotonic() - asked >= ANSWER_WAIT:
                self._no_answer(f"perception did not answer in {ANSWER_WAIT:g} s")
            return None
        try:
            answer = wire.decode(answers[0], wire.FreeDistance)
        except wire.WireError as exc:
            self._no_answer(f"perception's answer: {exc}: {answers[0][:SHOWN]!r}")
            return None
        return ahead.room(answer, ROBOT)

    def _no_answer(self, why: str) -> None:
        told = f"{self.node.name}: {why}; the free distance ahead is no longer asked"
        print(told, file=sys.stderr)
        self.unanswered = True

    def _wake(self, batch: wire.Batch) -> int | None:
        """The tick of the next batch the core needs: on the grid of every EVERY-th tick,
        where it would have stepped anyway (nothing happens in between); None: the next."""
        at = self.core.wakes_at()
        if at is None:
            return None
        at = min(at, batch.t + HEARTBEAT)  # the heartbeat's next beat
        first = math.ceil(batch.tick + (at - batch.t) / batch.dt - 1e-6)
        tick = max(first, batch.tick + EVERY)
        return tick + -tick % EVERY

    def _placement(self) -> str:
        """Tell the vehicle where it was put: the start place, known to START_SIGMA."""
        cov = [[START_SIGMA[i] ** 2 if i == j else 0.0 for j in range(3)] for i in range(3)]
        return protocol.reset_pos(self.start, cov)

    def run(self) -> None:
        if not self.node.join_lockstep(EVERY, EVERY, WANTS, ends=True):
            return
        try:
            while (batch := self.node.next_batch()) is not None:
                ack = self._step(batch)
                self._journal(batch.t)
                for event in ack.events:
                    self._event(event)
                for alarm in ack.alarms:
                    self.node.put(self.node.keys.alarms, alarm)
                if ack.plan is not None:
                    self.node.put(self.node.keys.plan, ack.plan)
                self.sent = ack.commands
                self.node.put(self.node.keys.ack(self.node.name), ack)
        finally:
            self.node.leave_lockstep()

    def _journal(self, t: float) -> None:
        """The goals changed by the step at sim time t, journaled before it is acted on;
        and every JOURNAL_EVERY s of sim time, that the supervisor got there."""
        changes = self.core.journal_changes()
        if self.journal is not None and (changes or t >= self.journaled_t + JOURNAL_EVERY):
            self.journal.write(t, changes)
            self.journaled_t = t


def _journaled(journal: Journal, core: SupervisorCore) -> Journaled | None:
    """What the journal holds of the core's mission, to resume from; None when it holds no
    mission for the robot, and it is begun with the core's. InvalidInput for a journal of
    another mission."""
    journaled = journal.read()
    if journaled is None:
        journal.begin(core.plan, core.windows, core.journal_changes())
        return None
    if journaled.plan != core.plan or journaled.windows != core.windows:
        raise InvalidInput.single(
            journal.path,
            f"the journal holds another mission for {journal.robot} (its plan differs from "
            "this one's): give a new journal, or the mission it was written for",
        )
    return journaled


def plan_message(plan: Plan, t: float) -> wire.MissionPlan:
    """A plan as the supervisor announces it on `supervisor/plan`: the planner's own fields,
    its subgoals' kinds as text."""
    return msgspec.convert({**dataclasses.asdict(plan), "t": t}, wire.MissionPlan)


def serve(
    core: SupervisorCore,
    start: tuple[float, float, float],
    robot: str,
    options: BusOptions,
    leave_with_clock: bool = True,
    journal: Path | None = None,
) -> None:
    """The supervisor node's life: its journal read (resumed from if it holds the mission,
    begun if not), its session open, it flies the mission until it stops (or the sim's
    clock ends, `leave_with_clock`). InvalidInput for a journal it cannot use."""
    book = Journal(journal, robot) if journal is not None else None
    try:
        resuming = _journaled(book, core) if book is not None else None
        with Node("supervisor", robot, options, leave_with_clock) as node:
            SupervisorNode(node, core, start, book, resuming).run()
    finally:
        if book is not None:
            book.close()
