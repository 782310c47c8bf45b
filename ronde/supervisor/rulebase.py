"""The supervisor's CLIPS rule base (paper §2.1, §2.2): the shipped contexts in
`ronde/rules/`, then a user's own `.clp` files, in one CLIPS environment.

Python's part is thin: it asserts the facts (the network of places, the tasks, the plan's
subgoals as goals, the robot, the clock, percepts, behaviour outcomes), answers the graph
queries the rules call (`ronde-route`, `ronde-route-here`, `ronde-in-region`,
`ronde-time`) under the route costs the rules raised, decayed to the clock's time, hears
every goal change (`ronde-goal-changed`) and hands back the `request` facts the rules
assert. What to do, and when, the rules decide.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from contextlib import ExitStack
from dataclasses import dataclass
from importlib.resources import as_file, files
from pathlib import Path
from typing import Any

import clips
import networkx as nx

from ronde.diagnostics import Diagnostic, InvalidInput
from ronde.missions.planner import Infeasible, Plan, SubgoalKind, route_between
from ronde.missions.taskfile import Mission
from ronde.missions.times import format_time
from ronde.places.model import PlaceNetwork, Point
from ronde.places.regions import REGION_MARGIN, in_area, region_points
from ronde.supervisor.goal import Goal
from ronde.supervisor.resume import GoalState

MAIN_FILE = "main.clp"
CONTEXT_FILES = (  # each context's file first; EVALUATE's rules by concern
    "report.clp",
    "evaluate.clp",
    "evaluate-recovery.clp",
    "evaluate-obstacles.clp",
    "evaluate-cancel.clp",
    "evaluate-lost.clp",
    "evaluate-watch.clp",
    "select.clp",
    "expand.clp",
    "commit.clp",
    "dispatch.clp",
)
RULES_FILE = "<rules>"  # where a run-time error of the rules is reported
CLIPS_MESSAGE = re.compile(r" ?(?=\[[A-Z]+\d+\] )")  # where each of CLIPS's messages starts
CLIPS_LOCATION = re.compile(r"^\[\w+\] .*?, Line (\d+): ")
TEMPLATES = ("place", "route", "region", "task", "goal", "hold-back", "robot", "clock")
TEMPLATES += ("percept", "alarm", "outcome", "request", "cancel", "blocked")


@dataclass(frozen=True)
class RaisedCost:
    """A route's time factor raised to `factor` at time `since`, its excess over 1 halving
    every `half_life` seconds."""

    factor: float
    since: float
    half_life: float

    def at(self, t: float) -> float:
        """The factor at time t: 1 + (factor - 1) 2^(-(t - since) / half_life)."""
        return 1.0 + (self.factor - 1.0) * 2.0 ** (-max(t - self.since, 0.0) / self.half_life)


@dataclass(frozen=True)
class Request:
    """A command the rules asserted for Python to carry out."""

    kind: str
    goal: str
    args: tuple[Any, ...]


class _Capture(clips.Router):
    """Everything CLIPS writes, kept instead of printed: rule output, warnings, errors."""

    def __init__(self) -> None:
        super().__init__("ronde-capture", 30)  # below clipspy's error router, which shares
        self.output = ""
        self.errors = ""

    def query(self, name: str) -> bool:
        return name in ("stdout", "stdwrn", "stderr")

    def write(self, name: str, message: str) -> None:
        if name == "stderr":
            self.errors += message
        else:
            self.output += message


class RuleBase:
    """The shipped rule files in a fixed order, then every `*.clp` of each of `rule_dirs`
    in name order. A user file CLIPS refuses raises InvalidInput naming it and the line.

    A user's rule goes into a context by its name, `(defrule EVALUATE::mine ...)`; one
    outside any context is MAIN's and runs at the end of each cycle. Rules of a module of
    the user's own run only when they declare `(auto-focus TRUE)`."""

    def __init__(self, rule_dirs: Sequence[Path] = ()) -> None:
        self.env = clips.Environment()
        self._capture = _Capture()
        self.env.add_router(self._capture)
        self.graph = nx.DiGraph()
        self.costs: dict[tuple[str, str], RaisedCost] = {}  # the route costs the rules raised
        self.t = 0.0  # the clock's time
        self._regions: dict[str, list[Point]] = {}
        self._changes: list[Goal] = []
        self._fired = False  # whether a rule fired since the requests were last taken
        user_files = _user_files(rule_dirs)
        with ExitStack() as stack:
            rules = files("ronde") / "rules"
            self._load(stack.enter_context(as_file(rules / MAIN_FILE)), shipped=True)
            self._define_functions()
            for name in CONTEXT_FILES:
                self._load(stack.enter_context(as_file(rules / name)), shipped=True)
        main = self.env.find_module("MAIN")
        for path in user_files:
            self.env.current_module = main  # a file's rules outside any context are MAIN's
            self._load(path, shipped=False)
        self.env.reset()
        self._templates = {name: self.env.find_template(name) for name in TEMPLATES}
        self._clock = self._templates["clock"].assert_fact(t=0.0)
        self._robot = self._templates["robot"].assert_fact(x=0.0, y=0.0, theta=0.0)
        self._pose = (0.0, 0.0, 0.0)  # the robot fact's x, y, theta
        self._leg: tuple[str, ...] = ()  # and its leg
        self._percepts = 0

    # Facts (§2.2): the network of places, the mission, the plan.

    def assert_network(self, network: PlaceNetwork, graph: nx.DiGraph) -> None:
        """A place fact per place, a route fact per direction of each route, a region fact
        per region; `graph` answers the route queries."""
        self.graph = graph
        for name, place in network.places.items():
            self._templates["place"].assert_fact(
                name=clips.Symbol(name), x=place.x, y=place.y, radius=place.radius
            )
        for a, b, data in graph.edges(data=True):
            self._templates["route"].assert_fact(
                **{"from": clips.Symbol(a), "to": clips.Symbol(b)},
                length=float(data["length"]),
                time=float(data["time"]),
                procedure=clips.Symbol(str(data["procedure"])),
            )
        for name, places in network.regions.items():
            self._templates["region"].assert_fact(name=clips.Symbol(name), places=_symbols(places))
            self._regions[name] = region_points(network, name)

    def assert_mission(self, mission: Mission) -> None:
        """A task fact per task."""
        for task in mission.tasks:
            self._templates["task"].assert_fact(
                id=clips.Symbol(task.id),
                kind=clips.Symbol(str(task.kind)),
                place=_symbol(task.place),
                region=_symbol(task.region),
                event=_symbol(task.event),
                start=float(task.window.start),
                end=float(task.window.end),
            )

    def assert_plan(self, plan: Plan) -> list[str]:
        """The plan's subgoals as formulated goals g1, g2, ... in plan order, each
        positional one after the positional one before it; their ids."""
        ids = []
        before = "none"
        for number, subgoal in enumerate(plan.subgoals, start=1):
            goal = f"g{number}"
            positional = subgoal.kind is not SubgoalKind.watch
            self._templates["goal"].assert_fact(
                id=clips.Symbol(goal),
                task=clips.Symbol(subgoal.task),
                kind=clips.Symbol(str(subgoal.kind)),
                places=_symbols(subgoal.places),
                region=_symbol(subgoal.region),
                start=float(subgoal.start),
                end=float(subgoal.end),
                after=clips.Symbol(before if positional else "none"),
                origin=clips.Symbol(goal),
            )
            if positional:
                before = goal
            ids.append(goal)
        return ids

    # Facts that change as the robot runs.

    def set_clock(self, t: float) -> None:
        self.t = float(t)
        self._clock.modify_slots(t=self.t)

    def set_robot(self, x: float, y: float, theta: float, leg: Sequence[str] = ()) -> None:
        """Where the robot is, and the leg of the route it drives (none when it drives none).
        Only what changed is put: CLIPS leaves a fact whose slots keep their values as it
        was, so the rules see the same either way (a robot standing still, a leg driven on)."""
        slots: dict[str, object] = {}
        pose = (float(x), float(y), float(theta))
        if pose != self._pose:
            self._pose = pose
            slots.update(x=pose[0], y=pose[1], theta=pose[2])
        if tuple(leg) != self._leg:
            self._leg = tuple(leg)
            slots["leg"] = _symbols(leg)
        if slots:
            self._robot.modify_slots(**slots)

    def set_behaviour(self, name: str | None) -> None:
        """The positional behaviour the robot is running, or None when it runs none."""
        self._robot.modify_slots(
            busy=clips.Symbol("TRUE" if name else "FALSE"), behaviour=clips.Symbol(name or "none")
        )

    def assert_percept(
        self,
        kind: str,
        x: float,
        y: float,
        t: float,
        route: Sequence[str] = (),
        door: str | None = None,
    ) -> str:
        """A perception event, with the route it blocks and its door if it names them; its id."""
        self._percepts += 1
        percept = f"p{self._percepts}"
        self._templates["percept"].assert_fact(
            id=clips.Symbol(percept),
            kind=clips.Symbol(kind),
            x=float(x),
            y=float(y),
            t=float(t),
            route=_symbols(route),
            door=_symbol(door),
        )
        return percept

    def assert_cancel(self, task: str | None, at: str | None) -> None:
        """A user cancelled `task`, or the whole mission when None, with the robot last at
        place `at` of a route it was on (None when on none)."""
        self._templates["cancel"].assert_fact(
            task=clips.Symbol(task or "nil"), at=clips.Symbol(at or "nil")
        )

    def assert_outcome(self, goal: str, status: str, reason: str, leg: Sequence[str] = ()) -> None:
        """How a dispatched goal's behaviour ended: done or failed, why, on which leg."""
        self._templates["outcome"].assert_fact(
            goal=clips.Symbol(goal), status=clips.Symbol(status), reason=reason, leg=_symbols(leg)
        )

    # Running the rules.

    def settle(self) -> None:
        """Let the rules hear of the facts asserted so far, without running a cycle."""
        self._run()

    def cycle(self) -> int:
        """One servo cycle through the contexts (§2.1); the number of rules fired."""
        self.env.call("servo-cycle")
        return self._run()

    def _run(self) -> int:
        """Run the agenda; a rule that fails raises InvalidInput with CLIPS's message."""
        fired = self.env.run()
        self._fired = self._fired or fired > 0
        if self._capture.errors:
            message, self._capture.errors = self._capture.errors, ""
            self.env.clear_focus()
            raise InvalidInput.single(RULES_FILE, " ".join(message.split()))
        return fired

    def take_requests(self) -> list[Request]:
        """The requests the rules asserted, retracted as they are handed over (none when no
        rule fired since the last call: only the rules assert them)."""
        if not self._fired:
            return []
        self._fired = False
        taken = []
        for fact in list(self._templates["request"].facts()):
            taken.append(Request(str(fact["kind"]), str(fact["goal"]), tuple(fact["args"])))
            fact.retract()
        return taken

    def take_changes(self) -> list[Goal]:
        """Every goal as each change since the last call left it, in the order the rules
        made them."""
        changes, self._changes = self._changes, []
        return changes

    def take_output(self) -> list[str]:
        """The lines the rules printed since the last call."""
        output, self._capture.output = self._capture.output, ""
        return [line for line in output.splitlines() if line.strip()]

    def retries(self) -> list[float]:
        """When each route found blocked may be tried again (the `until` of `blocked`)."""
        return [float(fact["until"]) for fact in self._templates["blocked"].facts()]

    def goal_states(self, ids: Sequence[str]) -> list[GoalState]:
        """Every slot of the goals `ids` (those the rules have), in that order."""
        if not ids:
            return []
        facts = {str(fact["id"]): fact for fact in self._templates["goal"].facts()}
        return [_goal_state(facts[goal]) for goal in ids if goal in facts]

    def restore_goals(self, goals: Sequence[GoalState]) -> None:
        """Put the goals' facts in these states (a supervisor resuming from its journal):
        a goal the rules have is modified, any other asserted; the rules hear of them with
        the next `settle` or cycle."""
        facts = {str(fact["id"]): fact for fact in self._templates["goal"].facts()}
        for goal in goals:
            slots = {
                "task": clips.Symbol(goal.task),
                "kind": clips.Symbol(goal.kind),
                "places": _symbols(goal.places),
                "region": _symbol(goal.region),
                "start": float(goal.start),
                "end": float(goal.end),
                "after": clips.Symbol(goal.after),
                "origin": clips.Symbol(goal.origin),
                "attempt": int(goal.attempt),
                "on": _symbols(goal.on),
                "status": clips.Symbol(goal.status),
                "verdict": clips.Symbol(goal.verdict),
                "reason": goal.reason,
            }
            fact = facts.get(goal.id)
            if fact is None:
                self._templates["goal"].assert_fact(id=clips.Symbol(goal.id), **slots)
            else:
                fact.modify_slots(**slots)

    def hold_backs(self) -> dict[str, list[str]]:
        """Goal id -> the conditions holding it back, in the order they were recorded."""
        held: dict[str, list[str]] = {}
        for fact in self._templates["hold-back"].facts():
            held.setdefault(str(fact["goal"]), []).append(str(fact["condition"]))
        return held

    # Loading.

    def _load(self, path: Path, shipped: bool) -> None:
        try:
            self.env.load(str(path))
        except clips.CLIPSError as error:
            if shipped:
                raise
            raise InvalidInput(_diagnostics(path, str(error))) from None
        finally:
            self._capture.errors = ""

    def _define_functions(self) -> None:
        """The graph queries and hooks the rules call, in MAIN, before any rule uses them."""
        functions = {
            "ronde-route": self._route,
            "ronde-route-here": self._route_here,
            "ronde-in-region": self._in_region,
            "ronde-time": format_time,
            "ronde-goal-changed": self._goal_changed,
        }
        for name, function in functions.items():
            self.env.define_function(function, name=name)

    def factors(self) -> dict[tuple[str, str], float]:
        """The routes' time factors now."""
        return {route: cost.at(self.t) for route, cost in self.costs.items()}

    def _route(self, a: str, b: str) -> list[clips.Symbol]:
        """§2.2: the quickest place sequence from a to b under the current costs; empty if
        there is none."""
        found = self._quickest(str(a), str(b), self.factors())
        return [] if found is None else _symbols(found[0])

    def _quickest(
        self, a: str, b: str, factors: dict[tuple[str, str], float]
    ) -> tuple[list[str], float] | None:
        """The quickest route from a to b, its places and time; None if there is none."""
        if a not in self.graph or b not in self.graph:
            return None
        try:
            places, _, time = route_between(self.graph, a, b, factors)
        except Infeasible:
            return None
        return places, time

    def _route_here(self, a: str, b: str, to: str) -> list[clips.Symbol]:
        """The quickest place sequence to `to` from the robot on its way along the leg
        a->b: back to a or on to b along the leg (its time by the share of the leg left,
        at the leg's cost), then the quickest route on; empty if there is none."""
        a, b, to = str(a), str(b), str(to)
        if not (self.graph.has_edge(a, b) or self.graph.has_edge(b, a)):
            return []
        here = (float(self._robot["x"]), float(self._robot["y"]))
        factors = self.factors()
        best: tuple[float, list[str]] | None = None
        for start, end in ((b, a), (a, b)):  # heading for `end`, from the side of `start`
            edge = (start, end) if self.graph.has_edge(start, end) else (end, start)
            data = self.graph.edges[edge]
            node = self.graph.nodes[end]
            share = math.dist(here, (node["x"], node["y"])) / max(data["length"], 1e-9)
            partial = data["time"] * share * factors.get(edge, 1.0)
            found = self._quickest(end, to, factors)
            if found is not None and (best is None or partial + found[1] < best[0]):
                best = (partial + found[1], found[0])
        return [] if best is None else _symbols(best[1])

    def _in_region(self, region: str, x: float, y: float) -> bool:
        points = self._regions.get(str(region))
        return points is not None and in_area(points, (float(x), float(y)), REGION_MARGIN)

    def _goal_changed(self, *slots: Any) -> None:
        goal, task, kind, start, end, status, verdict, reason, *places = slots  # places spliced
        names = tuple(str(place) for place in places)
        change = Goal(
            str(goal), str(task), str(kind), str(status), str(verdict), reason, names, start, end
        )
        self._changes.append(change)


def _user_files(rule_dirs: Sequence[Path]) -> list[Path]:
    paths: list[Path] = []
    for directory in rule_dirs:
        if not directory.is_dir():
            raise InvalidInput.single(directory, "no such directory of rule files")
        found = sorted(directory.glob("*.clp"))
        if not found:
            raise InvalidInput.single(directory, "no .clp rule files in this directory")
        paths += found
    return paths


def _diagnostics(path: Path, message: str) -> list[Diagnostic]:
    """Each of CLIPS's "[CODE] file, Line N: what" as file:line: what."""
    found = []
    for part in CLIPS_MESSAGE.split(" ".join(message.split())):
        if not part.strip():
            continue
        match = CLIPS_LOCATION.match(part)
        line = int(match.group(1)) if match else None
        text = part[match.end() :] if match else part
        found.append(Diagnostic(str(path), line, None, None, text))
    return found


def _goal_state(fact: clips.TemplateFact) -> GoalState:
    region = str(fact["region"])
    return GoalState(
        id=str(fact["id"]),
        task=str(fact["task"]),
        kind=str(fact["kind"]),
        places=tuple(str(place) for place in fact["places"]),
        region=None if region == "nil" else region,
        start=float(fact["start"]),
        end=float(fact["end"]),
        after=str(fact["after"]),
        origin=str(fact["origin"]),
        attempt=int(fact["attempt"]),
        on=tuple(str(place) for place in fact["on"]),
        status=str(fact["status"]),
        verdict=str(fact["verdict"]),
        reason=str(fact["reason"]),
    )


def _symbol(value: str | None) -> clips.Symbol:
    return clips.Symbol(value if value is not None else "nil")


def _symbols(values: Sequence[str]) -> list[clips.Symbol]:
    return [clips.Symbol(str(value)) for value in values]
