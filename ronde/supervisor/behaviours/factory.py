"""From a goal the rules dispatched to the behaviour that carries it out (§2.1 activate).

A DispatchRequest is what the supervisor core hands a behaviour factory; Behaviours is the
default factory, and the core takes any other BehaviourFactory a program gives it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from itertools import pairwise

import networkx as nx

from ronde.motion import DEFAULT_MOTION, MotionOptions
from ronde.places.model import PlaceNetwork, Surveillance
from ronde.supervisor.behaviours.behaviour import Behaviour
from ronde.supervisor.behaviours.follow_route import FollowRoute
from ronde.supervisor.behaviours.hold import Hold
from ronde.supervisor.behaviours.route_legs import RouteLegs
from ronde.supervisor.behaviours.survey import Survey


@dataclass(frozen=True)
class DispatchRequest:
    """A goal the rules dispatched, for a behaviour factory."""

    goal: str
    task: str
    kind: str  # route, wait, hold, visit, watch, or a kind of a user's rules
    places: tuple[str, ...]
    start: float
    end: float
    margin: float = 0.0  # m the arrival tolerance and a held place's radius are widened by


BehaviourFactory = Callable[[DispatchRequest], Behaviour | None]


class Behaviours:
    """The default behaviour factory: route -> FollowRoute over the places by each route's
    procedure and speed; wait and hold -> Hold (a robot waiting at a place for a window,
    pushed off it or relocalized away from it, goes back: a wait's Hold rests, looking
    only when the supervisor is woken); visit -> Survey, turning where the
    place is surveyed by turning; watch -> no motion (the rules watch). Each moves as
    `motion` says, at its route's speed on a route (at the motion's own from a place to
    itself)."""

    def __init__(
        self, network: PlaceNetwork, graph: nx.DiGraph, motion: MotionOptions = DEFAULT_MOTION
    ) -> None:
        self.network = network
        self.graph = graph
        self.motion = motion
        self.positions = {name: (p.x, p.y) for name, p in network.places.items()}

    def __call__(self, request: DispatchRequest) -> Behaviour | None:
        places = request.places
        margin = request.margin
        motion = replace(self.motion, tolerance=self.motion.tolerance + margin)
        if request.kind == "route":
            return self._route(list(places), motion)
        if request.kind in ("wait", "hold"):  # a wait at a place holds it too, resting
            place = self.network.places[places[0]]
            rests = request.kind == "wait"
            return Hold(place.x, place.y, place.radius + margin, request.end, motion, rests)
        if request.kind == "visit":
            surveyed = Surveillance.turn in self.network.places[places[0]].surveillance
            return Survey(surveyed, motion)
        return None

    def _route(self, places: list[str], motion: MotionOptions) -> RouteLegs:
        last = self.network.places[places[-1]]
        heading = None if last.heading is None else math.radians(last.heading)
        stretches: list[tuple[list[str], str, float]] = []  # places, procedure, speed
        for a, b in pairwise(places):
            edge = self.graph[a][b]
            procedure, speed = str(edge["procedure"]), float(edge["speed"])
            if stretches and procedure != "straight" and stretches[-1][1:] == (procedure, speed):
                stretches[-1][0].append(b)
            else:
                stretches.append(([a, b], procedure, speed))
        if not stretches:
            stretches.append((places, "straight", motion.speed))
        behaviours = []
        for index, (names, procedure, speed) in enumerate(stretches):
            ahead = names if index == 0 else names[1:]  # the first goes to where it starts
            end = heading if index == len(stretches) - 1 else None
            points = [self.positions[name] for name in ahead]
            leg_motion = replace(motion, speed=speed)
            behaviours.append((names, FollowRoute(points, leg_motion, procedure, end)))
        return RouteLegs(behaviours, self.positions)
