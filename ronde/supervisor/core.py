"""The supervisor core (paper §2.1): the symbolic servo loop of the rule base, with the
behaviour it dispatched.

Each step the core updates the clock and robot facts, steps the running behaviours
(telling the rules how any of them ended), runs one cycle of the contexts and carries out
the requests the rules made: it turns a dispatch into a behaviour instance, applies route
costs to the graph queries, and reports replans, alarms and goal changes. It decides
nothing itself. Pure and deterministic: no clock, no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import networkx as nx

from ronde import wire
from ronde.diagnostics import did_you_mean
from ronde.missions.planner import Plan
from ronde.missions.taskfile import Mission
from ronde.places.model import PlaceNetwork
from ronde.supervisor.behaviours import Behaviour, Hold, Observation, Status, Wait
from ronde.supervisor.behaviours.factory import BehaviourFactory, Behaviours, DispatchRequest
from ronde.supervisor.behaviours.route_legs import RouteLegs
from ronde.supervisor.degraded import PerceptionWatch
from ronde.supervisor.explain import explain, task_label
from ronde.supervisor.goal import Goal
from ronde.supervisor.resume import GoalState, resume
from ronde.supervisor.rulebase import RaisedCost, Request, RuleBase

MAX_ROUNDS = 8  # rule cycles in one step while the rules keep making requests
MAX_SLEEP = 2.0  # s: a supervisor with nothing to watch over still steps this often (a
# user's rules may keep timers of their own)


@dataclass
class StepOutput:
    """What one step produced: vehicle text commands, events and alarms to publish."""

    commands: list[str] = field(default_factory=list)
    events: list[wire.SupervisorEvent] = field(default_factory=list)
    alarms: list[wire.Alarm] = field(default_factory=list)


class SupervisorCore:
    """The supervisor of one robot on one mission: the rule base over the network and the
    plan, and the behaviours it dispatches."""

    def __init__(
        self,
        network: PlaceNetwork,
        graph: nx.DiGraph,
        mission: Mission,
        plan: Plan,
        rule_dirs: Sequence[Path] = (),
        behaviour_factory: BehaviourFactory | None = None,
    ) -> None:
        self.plan = plan  # the advance plan the rules start from (§2.2)
        self._rules = RuleBase(rule_dirs)
        self._rules.assert_network(network, graph)
        self._rules.assert_mission(mission)
        ids = self._rules.assert_plan(plan)
        start = network.places[plan.start_place]
        self._rules.set_robot(start.x, start.y, math.radians(start.heading or 0.0))
        self._factory = behaviour_factory or Behaviours(network, graph)
        self._graph = graph
        self._doors = list(network.doors)
        self._labels = {task.id: task_label(task) for task in mission.tasks}
        self._goals: dict[str, Goal] = {}
        self._dispatched: set[str] = set()
        self._active: dict[str, Behaviour] = {}  # goal id -> its running behaviour
        self._moving: str | None = None  # the goal whose behaviour moves the robot
        self._tasks = [task.id for task in mission.tasks]
        self.windows = {task.id: float(task.window.end) for task in mission.tasks}
        self._where = {name: (place.x, place.y) for name, place in network.places.items()}
        self._changed: dict[str, None] = {}  # the goals changed since the journal was told
        self._perception = PerceptionWatch()
        self._t = 0.0
        self._at = (start.x, start.y)  # where the robot was last seen
        self._pending = StepOutput()  # the goals formulated, told with the first step
        self._rules.settle()
        order = {goal: index for index, goal in enumerate(ids)}
        changes = sorted(self._rules.take_changes(), key=lambda change: order[change.id])
        self._report_changes(self._pending, changes)

    def step(self, obs: Observation) -> StepOutput:
        """One supervisor cycle at the vehicle's observation `obs`."""
        out, self._pending = self._pending, StepOutput()
        self._t, self._at = obs.t, (obs.x, obs.y)
        change = self._perception.update(obs.t)
        if change is not None:
            detail = {"heard": self._perception.heard, "margin": self._perception.margin}
            out.events.append(wire.SupervisorEvent(t=obs.t, kind=change, detail=detail))
        self._rules.set_clock(obs.t)
        self._rules.set_robot(obs.x, obs.y, obs.theta, self._leg() or ())
        for goal in list(self._active):
            self._step_behaviour(goal, obs, out)
        for _ in range(MAX_ROUNDS):
            self._rules.cycle()
            self._report_changes(out, self._rules.take_changes())
            requests = self._rules.take_requests()
            if not requests:
                break
            for request in requests:
                self._carry_out(request, obs, out)
        return out

    def percept(
        self, kind: str, x: float, y: float, t: float, detail: Mapping[str, object] | None = None
    ) -> None:
        """A perception event of `kind` at (x, y), time t; the rules see it next step, with
        the route it blocks (`detail` "route": [from, to]) and its door ("door") if it
        names them. A ValueError names a route that is no route of the network."""
        detail = detail or {}
        route = detail.get("route")
        door = detail.get("door")
        if route is not None:
            if not (
                isinstance(route, list | tuple)
                and len(route) == 2
                and self._graph.has_edge(*(str(place) for place in route))
            ):
                raise ValueError(f"percept {kind!r}: route {route!r} is no route of the network")
            route = [str(place) for place in route]
        if door is not None and str(door) not in self._doors:
            hint = did_you_mean(str(door), self._doors)
            raise ValueError(f"percept {kind!r}: door {door!r} is no door of the network{hint}")
        self._rules.assert_percept(kind, x, y, t, route or (), None if door is None else str(door))

    def hear_perception(self, t: float) -> None:
        """Perception was heard at sim time t: a percept, or a correction of the vehicle's
        estimate (ronde.supervisor.degraded)."""
        self._perception.hear(t)

    @property
    def degraded(self) -> bool:
        """Whether perception has gone silent (ronde.supervisor.degraded): the arrival
        margins of the behaviours dispatched are widened meanwhile."""
        return self._perception.degraded

    def cancel(self, task: str | None = None) -> list[str]:
        """Cancel a task, or the whole mission when None: its goals end failed, "cancelled",
        with the next step (the vehicle stops if one of them was moving it); the tasks
        cancelled, those of them not over yet. A ValueError names a task the mission does
        not have."""
        if task is not None and task not in self._tasks:
            raise ValueError(f"no task {task!r} in the mission{did_you_mean(task, self._tasks)}")
        going = {goal.task for goal in self._goals.values() if goal.status != "evaluated"}
        cancelled = [t for t in (self._tasks if task is None else [task]) if t in going]
        if not cancelled:
            return []
        at = None
        moving = self._active.get(self._moving) if self._moving else None
        if moving is not None and (task is None or self._goals[self._moving].task == task):
            leg = self._leg()
            at = leg[0] if leg else None
            self._pending.commands += moving.stop("cancelled")  # sent with the next step
        self._rules.assert_cancel(task, at)
        for goal in list(self._active):
            if task is None or self._goals[goal].task == task:
                self._end(goal, "failed", "cancelled", None)
        return cancelled

    def resume(self, goals: Sequence[GoalState], since: float, obs: Observation) -> None:
        """Take up the mission from the goals a supervisor before this one journaled, last
        at sim time `since`, the robot now at `obs` (ronde.supervisor.resume): their states
        are asserted into the rules before the first step; the goals the resume changed
        are told with it, after a "resumed" event that repeats the verdicts journaled (the
        last of them may have been journaled but never told)."""
        self._t, self._at = obs.t, (obs.x, obs.y)
        states = resume(goals, self.windows, since, obs.t, self._at, self._where)
        self._rules.restore_goals(states)
        self._rules.settle()
        self._goals = {goal.id: _view(goal) for goal in goals}
        self._pending = StepOutput()
        verdicts = {goal.id: goal.verdict for goal in goals if goal.status == "evaluated"}
        detail = {"since": since, "goals": len(goals), "verdicts": verdicts}
        self._pending.events.append(wire.SupervisorEvent(t=obs.t, kind="resumed", detail=detail))
        self._report_changes(self._pending, self._rules.take_changes())

    def journal_changes(self) -> list[GoalState]:
        """Every slot of each goal changed since the last call (the first call: every goal
        as formulated), for the journal."""
        changed, self._changed = list(self._changed), {}
        return self._rules.goal_states(changed)

    @property
    def looks_ahead(self) -> bool:
        """Whether the behaviour moving the robot drives a route, and so wants to know how far
        is free ahead (the observation's `room`)."""
        return isinstance(self._active.get(self._moving) if self._moving else None, RouteLegs)

    def _leg(self) -> tuple[str, str] | None:
        """The leg of the route the moving behaviour drives, nearest where the robot was
        last seen; None when it drives none."""
        moving = self._active.get(self._moving) if self._moving else None
        return moving.current_leg(self._at) if isinstance(moving, RouteLegs) else None

    @property
    def tasks(self) -> list[str]:
        """The mission's task ids, in order."""
        return list(self._tasks)

    def goals(self) -> list[Goal]:
        """Every goal as the rules last left it, in the order they were formulated."""
        return list(self._goals.values())

    def explain(self) -> list[str]:
        """For each goal not dispatched, the conditions that held it back."""
        return explain(self.goals(), self._rules.hold_backs(), self._labels, self._dispatched)

    def wakes_at(self) -> float | None:
        """The sim time of the next step the core needs if no percept comes first: None
        while a behaviour that needs every cycle runs (any but a Wait or a resting Hold: they
        steer, turn or watch the robot's place) or a stop is owed; else the first of the
        next start or end of a goal not evaluated, the end of a Wait or resting Hold, a
        blocked route's retry, or MAX_SLEEP from now. Stepping only then changes nothing: no
        rule of the shipped contexts can fire in between (a resting Hold looks where the
        robot is when woken, MAX_SLEEP at the latest)."""
        pending = self._pending
        if pending.commands or pending.events or pending.alarms:
            return None
        resting = [b for b in self._active.values() if _resting(b)]
        if len(resting) < len(self._active):
            return None
        t = self._t
        times = [t + MAX_SLEEP, *self._rules.retries()]
        if (silent := self._perception.due()) is not None:
            times.append(max(silent, t + 1e-6))
        times += [b.until for b in resting]
        for goal in self._goals.values():
            if goal.status != "evaluated":
                times += [goal.start, goal.end]
        return min(time for time in times if time > t)

    @property
    def finished(self) -> bool:
        """Whether every goal has been evaluated."""
        return all(goal.status == "evaluated" for goal in self._goals.values())

    def _step_behaviour(self, goal: str, obs: Observation, out: StepOutput) -> None:
        behaviour = self._active[goal]
        out.commands += behaviour.step(obs)
        if behaviour.status is not Status.running:
            leg = getattr(behaviour, "leg", None)  # where a route behaviour was blocked
            self._end(goal, str(behaviour.status), behaviour.reason, leg)

    def _end(self, goal: str, status: str, reason: str, leg: tuple[str, str] | None) -> None:
        self._active.pop(goal, None)
        if goal == self._moving:
            self._moving = None
            self._rules.set_behaviour(None)
        self._rules.assert_outcome(goal, status, reason, leg or ())

    def _carry_out(self, request: Request, obs: Observation, out: StepOutput) -> None:
        task = self._goals[request.goal].task if request.goal in self._goals else None
        if request.kind == "dispatch":
            self._dispatch(request.goal, obs, out)
        elif request.kind == "stop":
            (reason,) = request.args
            behaviour = self._active.get(request.goal)
            if behaviour is not None:
                leg = self._leg() if request.goal == self._moving else None
                out.commands += behaviour.stop(str(reason))
                self._end(request.goal, "failed", str(reason), leg)
        elif request.kind == "raise-cost":
            a, b, factor, since, half_life = request.args
            cost = RaisedCost(float(factor), float(since), float(half_life))
            self._rules.costs[(str(a), str(b))] = cost
            detail = {"from": str(a), "to": str(b), "cost": cost.factor}
            detail["half_life"] = cost.half_life
            out.events.append(wire.SupervisorEvent(t=self._t, kind="route-cost", detail=detail))
        elif request.kind == "replan":
            a, b = request.args
            detail = {"goal": request.goal, "blocked": f"{a}→{b}"}
            out.events.append(
                wire.SupervisorEvent(t=self._t, kind="replan", task=task, detail=detail)
            )
        elif request.kind == "alarm":
            event, region, x, y, t = request.args
            alarm = wire.Alarm(
                t=float(t), event=str(event), region=str(region), x=float(x), y=float(y)
            )
            out.alarms.append(alarm)
        else:
            detail = {"goal": request.goal, "args": [_plain(arg) for arg in request.args]}
            out.events.append(
                wire.SupervisorEvent(t=self._t, kind=request.kind, task=task, detail=detail)
            )

    def _dispatch(self, goal: str, obs: Observation, out: StepOutput) -> None:
        """§2.1 activate: the goal's behaviour, stepped at once."""
        view = self._goals[goal]
        self._dispatched.add(goal)
        margin = self._perception.margin
        request = DispatchRequest(
            goal, view.task, view.kind, view.places, view.start, view.end, margin
        )
        try:
            behaviour = self._factory(request)
        except ValueError as error:
            self._end(goal, "failed", f"cannot dispatch: {error}", None)
            return
        if behaviour is None:
            return
        self._active[goal] = behaviour
        if view.kind != "watch":
            self._moving = goal
            self._rules.set_behaviour(behaviour.name)
        self._step_behaviour(goal, obs, out)

    def _report_changes(self, out: StepOutput, changes: list[Goal]) -> None:
        for goal in changes:
            before = self._goals.get(goal.id)
            self._goals[goal.id] = goal
            self._changed[goal.id] = None
            if before and before.status == goal.status and before.verdict == goal.verdict:
                continue  # a change of places or order, not of the lifecycle
            detail = {"goal": goal.id, "kind": goal.kind, "status": goal.status}
            if goal.verdict != "none":
                detail["verdict"] = goal.verdict
            if goal.reason:
                detail["reason"] = goal.reason
            out.events.append(
                wire.SupervisorEvent(t=self._t, kind="goal", task=goal.task, detail=detail)
            )
        for line in self._rules.take_output():
            out.events.append(wire.SupervisorEvent(t=self._t, kind="rules", detail={"text": line}))


def _view(goal: GoalState) -> Goal:
    """A goal's state as the events and the explanation show it."""
    return Goal(
        goal.id,
        goal.task,
        goal.kind,
        goal.status,
        goal.verdict,
        goal.reason,
        goal.places,
        goal.start,
        goal.end,
    )


def _plain(value: object) -> object:
    """A CLIPS value as JSON takes it."""
    return value if isinstance(value, int | float) else str(value)


def _resting(behaviour: Behaviour) -> bool:
    """Whether a behaviour needs no step before it is woken: a Wait, a resting Hold."""
    return isinstance(behaviour, Wait) or (isinstance(behaviour, Hold) and behaviour.resting)
