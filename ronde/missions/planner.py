"""Advance planning (paper §2.2): each task of a mission decomposed into subgoals over the
place graph before execution, with times of arrival and the distance and time the mission
will take, and, before the robot moves, either a plan on time or every reason there is none.

The robot starts at a place at t0. Be-at and survey tasks move it: they run one after the
other in order of their window's start. Signal tasks are watches that run alongside.

Time of arrival along a route (the vehicle controller moves, then turns on the spot, §4.3):
each route is a move from rest to rest with the trapezoidal profile, each place a turn on
the spot from the heading of one route to the next; a route's time is multiplied by its
factor in `costs`, what the supervisor has learnt about it (a blocked route: a large one).
Routes themselves are the quickest by the graph's `time` (length / speed) times that factor.
Moves accelerate and turns turn as the behaviours will drive them: by their MotionOptions.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from enum import StrEnum
from itertools import pairwise

import networkx as nx

from ronde.angles import wrap
from ronde.missions.taskfile import Mission, Task, TaskKind, Window, check_against
from ronde.missions.times import format_time
from ronde.motion import DEFAULT_MOTION, MotionOptions
from ronde.places.model import PlaceNetwork, Surveillance

EPS = 1e-6  # s: two times this close are the same time
SURVEY_TURN = 2 * math.pi  # rad: a full turn on the spot to survey a place
EXACT_VISITS = 10  # surveys of up to this many places get the quickest tour, larger a short one

Costs = dict[tuple[str, str], float]
Found = dict[str, tuple[float, list[str]]]  # target -> (weight, places from the source)


class SubgoalKind(StrEnum):
    """What the robot does for a stretch of a task (paper §2.2)."""

    route = "route"
    wait = "wait"
    hold = "hold"
    visit = "visit"
    watch = "watch"


@dataclass(frozen=True)
class Subgoal:
    """One step of a plan, with its planned times in seconds from the mission start."""

    task: str  # task id
    kind: SubgoalKind
    places: tuple[str, ...]  # route: from..to; hold/wait/visit: (place,); watch: the region's
    start: float
    end: float  # planned end (ETA)
    distance: float = 0.0  # metres (route)
    region: str | None = None


@dataclass(frozen=True)
class Plan:
    """A mission's subgoals and the resources it needs."""

    subgoals: tuple[Subgoal, ...]  # in execution order (watch subgoals run concurrently)
    distance: float  # total metres
    duration: float  # s, end of the last subgoal
    start_place: str


class Infeasible(Exception):
    """A mission that cannot be done as asked, with every reason, each naming the task."""

    def __init__(self, reasons: list[str]) -> None:
        self.reasons = reasons
        super().__init__("\n".join(reasons))

    def __reduce__(self) -> tuple[type, tuple[list[str]]]:
        return Infeasible, (self.reasons,)  # pickled whole, for a run flown by a child


def profile_time(distance: float, speed: float, accel: float) -> float:
    """Time to go `distance` from rest to rest at cruise `speed`, accelerating and braking at
    `accel` (§4.3): d/v + v/a, or 2 sqrt(d/a) when too short to reach the speed."""
    if distance <= 0.0:
        return 0.0
    if distance >= speed * speed / accel:
        return distance / speed + speed / accel
    return 2.0 * math.sqrt(distance / accel)


def route_between(
    graph: nx.DiGraph, a: str, b: str, costs: Costs | None = None
) -> tuple[list[str], float, float]:
    """The quickest route from a to b: its places, length (m) and time (s, the sum of each
    route's length / speed times its cost factor); Infeasible if there is none."""
    router = _Router(graph, costs)
    found = router.search(a, {b}).get(b)
    if found is None:
        raise Infeasible([f"no route from {a} to {b}"])
    weight, places = found
    return places, router.length(places), weight


def survey_tour(
    graph: nx.DiGraph, start: str, places: list[str], costs: Costs | None = None
) -> list[str]:
    """The order in which to visit `places` from `start` (start first if it is one of them),
    short by the time of the quickest routes between them."""
    order, _ = _Router(graph, costs).tour(start, places)
    return order


def plan_mission(
    mission: Mission,
    network: PlaceNetwork,
    graph: nx.DiGraph,
    start: str,
    motion: MotionOptions = DEFAULT_MOTION,
    t0: float = 0.0,
    costs: Costs | None = None,
) -> Plan:
    """Decompose every task into subgoals (§2.2) for a robot at `start` at time t0, timed
    for behaviours that move as `motion` says.

    Raises InvalidInput for a task naming an unknown place or region, and Infeasible with
    every reason when the mission cannot be done on time."""
    check_against(mission, network)
    if start not in graph:
        raise Infeasible([f"start place {start} is not in {network.name}"])
    planner = _Planner(network, graph, _Router(graph, costs), motion, start, t0)
    positional = [task for task in mission.tasks if task.kind is not TaskKind.signal]
    reasons = _overlaps(positional, network)
    for task in sorted(positional, key=lambda task: task.window.start):
        if task.kind is TaskKind.be_at:
            planner.be_at(task)
        else:
            planner.survey(task)
    reasons += planner.reasons
    if reasons:
        raise Infeasible(reasons)
    watches = [_watch(task, network) for task in mission.tasks if task.kind is TaskKind.signal]
    subgoals = sorted(planner.subgoals + watches, key=lambda subgoal: subgoal.start)
    return Plan(
        subgoals=tuple(subgoals),
        distance=sum(subgoal.distance for subgoal in subgoals),
        duration=max((subgoal.end for subgoal in subgoals), default=t0),
        start_place=start,
    )


class _Router:
    """Quickest routes over one graph: A* toward the remaining targets, bounded by the
    straight-line distance to them times the fewest seconds any route takes per metre."""

    def __init__(self, graph: nx.DiGraph, costs: Costs | None) -> None:
        self.graph = graph
        self.costs = costs or {}
        for (a, b), factor in self.costs.items():
            if not (math.isfinite(factor) and factor > 0.0):
                raise ValueError(f"cost factor of {a} -> {b} must be positive, got {factor}")
        self.position = {name: (data["x"], data["y"]) for name, data in graph.nodes(data=True)}
        self.successors: dict[str, list[tuple[str, float]]] = {}  # place -> (next, weight)
        rate = math.inf  # the fewest seconds per metre of straight line along any route
        for a, routes in graph.adjacency():
            self.successors[a] = out = []
            for b, data in routes.items():
                weight = data["time"] * self.costs.get((a, b), 1.0)
                out.append((b, weight))
                span = math.dist(self.position[a], self.position[b])
                if span > 0.0 and weight < rate * span:
                    rate = weight / span
        self.seconds_per_metre = rate if math.isfinite(rate) else 0.0

    def factor(self, a: str, b: str) -> float:
        return self.costs.get((a, b), 1.0)

    def length(self, places: list[str]) -> float:
        return sum(self.graph[a][b]["length"] for a, b in pairwise(places))

    def search(self, source: str, targets: set[str]) -> Found:
        """The quickest route from `source` to each target it can reach."""
        found: Found = {}
        remaining = set(targets)
        if source in remaining:
            remaining.discard(source)
            found[source] = (0.0, [source])
        if not remaining:
            return found
        best = {source: 0.0}
        parent: dict[str, str] = {}
        settled: set[str] = set()
        bound = self._bound(remaining)
        reached = 0  # targets reached when an entry's bound was computed
        heap = [(bound(source), -0.0, source, reached)]
        successors, push, pop = self.successors, heapq.heappush, heapq.heappop
        while heap:
            f, minus_g, node, when = pop(heap)
            if node in settled:
                continue
            if when != reached:
                # the bound has grown since, as targets were reached: queue it again with it
                again = -minus_g + bound(node)
                if again > f:
                    push(heap, (again, minus_g, node, reached))
                    continue
            settled.add(node)
            g = -minus_g
            if node in remaining:
                remaining.discard(node)
                found[node] = (g, _walk_back(parent, node))
                if not remaining:
                    break
                bound, reached = self._bound(remaining), reached + 1
            for successor, weight in successors[node]:
                if successor in settled:
                    continue
                cost = g + weight
                if successor not in best or cost < best[successor]:
                    best[successor] = cost
                    parent[successor] = node
                    push(heap, (cost + bound(successor), -cost, successor, reached))
        return found

    def _bound(self, targets: set[str]) -> Callable[[str], float]:
        """A lower bound on the time from a place to the nearest of `targets`: the distance
        to the box around them at the fewest seconds per metre. It is consistent, so A*
        settles each place at its quickest time."""
        xs, ys = zip(*(self.position[target] for target in targets), strict=True)
        west, east, south, north = min(xs), max(xs), min(ys), max(ys)
        rate, position = self.seconds_per_metre, self.position

        def bound(node: str) -> float:
            x, y = position[node]
            dx = west - x if x < west else x - east if x > east else 0.0
            dy = south - y if y < south else y - north if y > north else 0.0
            return rate * math.hypot(dx, dy)

        return bound

    def tour(self, start: str, places: list[str]) -> tuple[list[str], dict[str, Found]]:
        """The visiting order of `places` from `start` and the routes between them: the
        metric closure of start and the places only, then an open-path tour over it."""
        wanted = list(dict.fromkeys(places))
        others = [place for place in wanted if place != start]
        targets = set(others)
        closure = {source: self.search(source, targets - {source}) for source in [start, *others]}
        nodes = [start, *others]
        times = [[_time(closure[a], b) if a != b else 0.0 for b in nodes] for a in nodes]
        order = [nodes[index] for index in _open_tour(times)]
        return ([start] if start in wanted else []) + order, closure


def _walk_back(parent: dict[str, str], node: str) -> list[str]:
    places = [node]
    while places[-1] in parent:
        places.append(parent[places[-1]])
    return places[::-1]


def _time(found: Found, target: str) -> float:
    return found[target][0] if target in found else math.inf


def _open_tour(times: list[list[float]]) -> list[int]:
    """Visit 1..n-1 from 0 without returning, in the least time by `times` (asymmetric):
    exactly for a few places, else a short tour by local search."""
    if len(times) - 1 <= EXACT_VISITS:
        return _exact_tour(times)
    return _improved_tour(times)


def _exact_tour(times: list[list[float]]) -> list[int]:
    """Held-Karp over subsets: quickest[mask][j], the least time from 0 through the places
    in `mask` ending at j, grows one place at a time."""
    k = len(times) - 1
    if k == 0:
        return []
    size = 1 << k
    quickest = [[math.inf] * k for _ in range(size)]
    previous = [[-1] * k for _ in range(size)]
    for j in range(k):
        quickest[1 << j][j] = times[0][j + 1]
    for mask in range(1, size):
        row = quickest[mask]
        inside = [j for j in range(k) if mask >> j & 1]
        outside = [m for m in range(k) if not mask >> m & 1]
        for j in inside:
            here = row[j]
            if here == math.inf:
                continue
            onward = times[j + 1]
            for m in outside:
                wider = mask | 1 << m
                time = here + onward[m + 1]
                if time < quickest[wider][m]:
                    quickest[wider][m] = time
                    previous[wider][m] = j
    mask = size - 1
    last = min(range(k), key=lambda j: (quickest[mask][j], j))
    if math.isinf(quickest[mask][last]):  # no tour reaches every place: the best effort
        return _improved_tour(times)
    order = []
    while last != -1:
        order.append(last + 1)
        last, mask = previous[mask][last], mask & ~(1 << last)
    return order[::-1]


def _improved_tour(times: list[list[float]]) -> list[int]:
    """The nearest neighbour's path, then 2-opt and or-opt moves while one shortens it."""
    left = set(range(1, len(times)))
    order: list[int] = []
    current = 0
    while left:
        current = min(left, key=lambda j: (times[current][j], j))
        order.append(current)
        left.remove(current)
    best = _path_time(times, order)
    improved = True
    while improved:
        improved = False
        for candidate in _moves(order):
            candidate_time = _path_time(times, candidate)
            if candidate_time < best - EPS:
                order, best, improved = candidate, candidate_time, True
                break
    return order


def _path_time(times: list[list[float]], order: list[int]) -> float:
    return sum(times[a][b] for a, b in pairwise([0, *order]))


def _moves(order: list[int]) -> Iterator[list[int]]:
    """Every 2-opt reversal of a stretch, then every move of a stretch of 1-3 places."""
    n = len(order)
    for i in range(n - 1):
        for j in range(i + 1, n):
            yield order[:i] + order[i : j + 1][::-1] + order[j + 1 :]
    for size in (1, 2, 3):
        for i in range(n - size + 1):
            stretch, rest = order[i : i + size], order[:i] + order[i + size :]
            for k in range(len(rest) + 1):
                if k != i:
                    yield rest[:k] + stretch + rest[k:]


def _overlaps(tasks: list[Task], network: PlaceNetwork) -> list[str]:
    """Tasks that need the robot at two places at once: overlapping holds at different
    places, and a survey whose whole window falls in a hold elsewhere."""
    reasons = []
    for index, first in enumerate(tasks):
        for second in tasks[index + 1 :]:
            a, b = first.window, second.window
            if not (a.start < b.end and b.start < a.end):
                continue
            if first.kind is TaskKind.be_at and second.kind is TaskKind.be_at:
                if first.place != second.place:
                    reasons.append(
                        f"{first.id} and {second.id} overlap: the robot cannot be at"
                        f" {first.place} during {_span(a)} and at {second.place}"
                        f" during {_span(b)}"
                    )
                continue
            hold, survey = (first, second) if first.kind is TaskKind.be_at else (second, first)
            if hold.kind is not TaskKind.be_at or survey.kind is not TaskKind.survey:
                continue
            within = (
                hold.window.start <= survey.window.start and survey.window.end <= hold.window.end
            )
            if within and set(network.regions[str(survey.region)]) != {hold.place}:
                reasons.append(
                    f"{first.id} and {second.id} overlap: the robot cannot survey"
                    f" {survey.region} during {_span(survey.window)} while at {hold.place}"
                    f" during {_span(hold.window)}"
                )
    return reasons


def _watch(task: Task, network: PlaceNetwork) -> Subgoal:
    places = tuple(dict.fromkeys(network.regions[str(task.region)]))
    window = task.window
    return Subgoal(task.id, SubgoalKind.watch, places, window.start, window.end, region=task.region)


def _span(window: Window) -> str:
    return f"{format_time(window.start)}-{format_time(window.end)}"


def _at_least(seconds: float) -> str:
    """A time of arrival, rounded up: never earlier than the robot can be there."""
    return format_time(math.ceil(seconds - EPS))


def _turn_angle(heading: float, direction: float) -> float:
    """The smallest turn from `heading` to `direction`, in [0, pi]."""
    return abs(wrap(direction - heading))


class _Planner:
    """The robot as the plan moves it: where it is, since when, facing where."""

    def __init__(
        self,
        network: PlaceNetwork,
        graph: nx.DiGraph,
        router: _Router,
        motion: MotionOptions,
        start: str,
        t0: float,
    ) -> None:
        self.network = network
        self.graph = graph
        self.router = router
        self.accel = motion.accel  # m/s^2
        self.turn_speed = math.radians(motion.turn_speed)  # rad/s
        self.turn_accel = math.radians(motion.turn_accel)  # rad/s^2
        self.place = start
        self.now = t0
        self.since = t0  # when the robot came to the place it is at
        self.heading = self._place_heading(start)  # None: facing its first route
        self.subgoals: list[Subgoal] = []
        self.reasons: list[str] = []

    def be_at(self, task: Task) -> None:
        """Route to the place, wait there for the window, hold it through the window."""
        place, window = str(task.place), task.window
        if place != self.place:
            found = self.router.search(self.place, {place}).get(place)
            if found is None:
                self.reasons.append(f"{task.id}: no route from {self.place} to {place}")
                return
            self._drive(task, found[1], self._place_heading(place))
        if self.since > window.start + EPS:
            self.reasons.append(
                f"{task.id}: {place} cannot be reached before {format_time(window.start)}:"
                f" earliest arrival {_at_least(self.since)}"
            )
        self._wait(task, window.start)
        end = max(window.end, self.now)
        self.subgoals.append(Subgoal(task.id, SubgoalKind.hold, (place,), self.now, end))
        self.now = end

    def survey(self, task: Task) -> None:
        """Route from place to place of the region, visiting each within the window."""
        region, window = str(task.region), task.window
        order, closure = self.router.tour(self.place, self.network.regions[region])
        for index, place in enumerate(order):
            if place != self.place:
                found = closure[self.place].get(place)
                if found is None:
                    self.reasons.append(f"{task.id}: no route from {self.place} to {place}")
                    return
                self._drive(task, found[1], None)
            if index == 0:
                self._wait(task, window.start)
            end = self.now + self._visit_time(place)
            self.subgoals.append(
                Subgoal(task.id, SubgoalKind.visit, (place,), self.now, end, region=region)
            )
            self.now = end
        if self.now > window.end + EPS:
            self.reasons.append(
                f"{task.id}: {region} cannot be surveyed by {format_time(window.end)}:"
                f" the last visit, at {order[-1]}, ends at {_at_least(self.now)},"
                f" {math.ceil(self.now - window.end - EPS)} s late"
            )

    def _wait(self, task: Task, until: float) -> None:
        if self.now < until:
            self.subgoals.append(Subgoal(task.id, SubgoalKind.wait, (self.place,), self.now, until))
            self.now = until

    def _drive(self, task: Task, places: list[str], heading: float | None) -> None:
        """Follow `places`, ending facing `heading` if given."""
        duration = self._route_time(places, heading)
        distance = self.router.length(places)
        arrival = self.now + duration
        self.subgoals.append(
            Subgoal(task.id, SubgoalKind.route, tuple(places), self.now, arrival, distance)
        )
        self.now = self.since = arrival
        self.place = places[-1]

    def _route_time(self, places: list[str], heading: float | None) -> float:
        """Moves along the routes and turns on the spot between them (§4.3), updating the
        heading the robot ends with."""
        position = self.router.position
        total = 0.0
        for a, b in pairwise(places):
            (xa, ya), (xb, yb) = position[a], position[b]
            if (xa, ya) != (xb, yb):
                total += self._turn_to(math.atan2(yb - ya, xb - xa))
            data = self.graph[a][b]
            move = profile_time(data["length"], data["speed"], self.accel)
            total += move * self.router.factor(a, b)
        if heading is not None:
            total += self._turn_to(heading)
        return total

    def _turn_to(self, direction: float) -> float:
        """The time to turn on the spot to face `direction`; the robot then faces it."""
        heading, self.heading = self.heading, direction
        if heading is None:
            return 0.0
        angle = _turn_angle(heading, direction)
        return profile_time(angle, self.turn_speed, self.turn_accel)

    def _visit_time(self, place: str) -> float:
        """A full turn on the spot where the place is surveyed by turning, else nothing."""
        if Surveillance.turn in self.graph.nodes[place]["surveillance"]:
            return profile_time(SURVEY_TURN, self.turn_speed, self.turn_accel)
        return 0.0

    def _place_heading(self, place: str) -> float | None:
        heading = self.graph.nodes[place]["heading"]
        return None if heading is None else math.radians(heading)
