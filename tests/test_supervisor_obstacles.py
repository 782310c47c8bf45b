"""The rule base on obstacles perception saw (§2.4): a route-blocked or door-closed percept
stops the robot short, raises that route's cost (decaying with its half-life, so that a
route cleared since is used again) and replans the mission from where the robot stands.
The shipped rules, the real behaviours, percepts asserted as the supervisor node asserts
them."""

from __future__ import annotations

import pytest
from test_supervisor_core import RING, SCRIPTED, goal, scripted

from ronde.missions.planner import plan_mission
from ronde.missions.taskfile import parse_mission
from ronde.places.graph import build_graph
from ronde.places.model import Door, Place, PlaceNetwork, Route
from ronde.supervisor.behaviours import Observation
from ronde.supervisor.behaviours.factory import BehaviourFactory
from ronde.supervisor.core import StepOutput, SupervisorCore
from ronde.supervisor.rulebase import RaisedCost
from ronde.wire import SupervisorEvent

DT = 0.5  # s between steps
HALF_LIFE = 60.0  # s: ?*cost-half-life* of main.clp
# a, b and c in a line; from b, a second way to c by e.
FORK = PlaceNetwork(
    name="fork",
    places={
        "a": Place(x=0.0, y=0.0),
        "b": Place(x=10.0, y=0.0),
        "c": Place(x=20.0, y=0.0),
        "e": Place(x=15.0, y=5.0),
    },
    routes=[
        Route(from_="a", to="b", speed=0.5),
        Route(from_="b", to="c", speed=0.5),
        Route(from_="b", to="e", speed=0.5),
        Route(from_="e", to="c", speed=0.5),
    ],
    doors={"d-bc": Door(segment=((15.0, -1.0), (15.0, 1.0)), open=True)},
)


class Robot:
    """A supervisor and the place its robot stands at, whatever it is told; the real
    behaviours unless `factory` gives others."""

    def __init__(
        self,
        tasks: str,
        network: PlaceNetwork,
        at: tuple[float, float],
        factory: BehaviourFactory | None = None,
    ) -> None:
        graph = build_graph(network)
        mission = parse_mission(tasks)
        plan = plan_mission(mission, network, graph, "a")
        self.core = SupervisorCore(network, graph, mission, plan, behaviour_factory=factory)
        self.at = at
        self.t = 0.0
        self.events: list[SupervisorEvent] = []
        self.commands: list[str] = []

    def step(self) -> StepOutput:
        out = self.core.step(Observation(self.t, *self.at, 0.0, 0.0, 0.0, "HOLD", "HOLD"))
        self.events += out.events
        self.commands += out.commands
        self.t += DT
        return out

    def until(self, t: float) -> None:
        while self.t <= t + 1e-9:
            self.step()

    def kinds(self, kind: str) -> list[dict]:
        return [e.detail for e in self.events if e.kind == kind]


def test_a_route_seen_blocked_ahead_stops_the_robot_raises_the_cost_and_replans_from_here():
    robot = Robot("be at c during 00:01:30-00:02:00\n", RING, at=(0.0, 0.0))
    robot.until(5.0)
    assert goal(robot.core, "g1").places == ("a", "b", "c")  # dispatched, on the leg a→b
    robot.core.percept("route-blocked", 10.0, 5.0, 5.0, {"route": ["b", "c"], "along": 5.0})
    out = robot.step()
    assert out.commands[1] == "stop"  # in the step the percept came with, after the drive's
    assert out.commands[0].startswith("m ") and out.commands[2].startswith("t 90.000")  # to d
    stopped = goal(robot.core, "g1")
    assert (stopped.verdict, stopped.reason) == ("failed", "stopped short: route b→c seen blocked")
    assert robot.kinds("replan") == [{"goal": "g1", "blocked": "b→c"}]
    assert sorted(robot.kinds("route-cost"), key=lambda d: d["from"]) == [
        {"from": "b", "to": "c", "cost": 1000.0, "half_life": HALF_LIFE},
        {"from": "c", "to": "b", "cost": 1000.0, "half_life": HALF_LIFE},
    ]
    retry = goal(robot.core, "g1-2")  # from where it stands, at a: round by d
    assert (retry.places, retry.status) == (("a", "d", "c"), "dispatched")
    assert goal(robot.core, "g2").status == "formulated"  # the wait at c follows the retry


def test_the_replan_starts_from_the_robot_back_or_on_along_its_leg_whichever_is_quicker():
    """On the leg a→b, 6 m along, b→c seen blocked: on to b and round by e, not back to a
    (whose only way is through b)."""
    robot = Robot("be at c during 00:02:00-00:02:30\n", FORK, at=(6.0, 0.0))
    robot.until(2.0)
    robot.core.percept("door-closed", 15.0, 0.0, 2.0, {"door": "d-bc", "route": ["b", "c"]})
    robot.step()
    assert goal(robot.core, "g1").reason == "stopped short: route b→c seen blocked"
    assert goal(robot.core, "g1-2").places == ("b", "e", "c")
    robot = Robot("be at c during 00:02:00-00:02:30\n", RING, at=(6.0, 0.0))
    robot.until(2.0)
    robot.core.percept("route-blocked", 10.0, 5.0, 2.0, {"route": ["c", "b"]})  # either way
    robot.step()
    assert goal(robot.core, "g1-2").places == ("a", "d", "c")  # back: a is the quicker


def test_a_route_seen_blocked_behind_the_robot_or_off_its_route_does_not_stop_it():
    robot = Robot("be at c during 00:01:30-00:02:00\n", RING, at=(0.0, 0.0))
    robot.until(5.0)
    robot.core.percept("route-blocked", 0.0, 5.0, 5.0, {"route": ["d", "a"]})
    out = robot.step()
    assert "stop" not in out.commands
    assert goal(robot.core, "g1").status == "dispatched"
    assert len(robot.kinds("route-cost")) == 2  # but its cost is raised
    assert robot.kinds("replan") == []


def test_a_goal_planned_through_a_route_seen_blocked_is_planned_again_before_it_starts():
    """The hold at a runs 30 s late (a stand-in behaviour): the route to c, expanded at
    60 s, waits for the robot; b→c seen blocked meanwhile, it is planned round by d."""
    tasks = "be at a during 00:00:30-00:01:00\nbe at c during 00:03:00-00:03:30\n"
    robot = Robot(tasks, RING, at=(0.0, 0.0), factory=scripted(g2={"late": 30.0}))
    robot.until(70.0)
    later = goal(robot.core, "g3")
    assert (later.places, later.status) == (("a", "b", "c"), "expanded")
    robot.core.percept("route-blocked", 10.0, 5.0, 70.0, {"route": ["b", "c"]})
    robot.step()
    assert goal(robot.core, "g3").places == ("a", "d", "c")
    assert robot.kinds("replan") == []  # nothing was stopped


def test_the_raised_cost_decays_with_its_half_life_and_a_cleared_route_is_used_again():
    """b→c seen blocked at 5 s (stand-in behaviours, done on time): the way back from c,
    planned at 2 min, goes round by d; twenty minutes later the factor is down to 1.001 and
    the next visit to c, from 20:30, goes by b again."""
    tasks = (
        "be at c during 00:01:30-00:02:00\n"
        "be at a during 00:20:00-00:20:30\n"
        "be at c during 00:25:00-00:25:30\n"
    )
    robot = Robot(tasks, RING, at=(0.0, 0.0), factory=SCRIPTED)
    robot.until(5.0)
    robot.core.percept("route-blocked", 10.0, 5.0, 5.0, {"route": ["b", "c"]})
    robot.step()
    cost = RaisedCost(1000.0, 5.0, HALF_LIFE)
    assert cost.at(5.0) == 1000.0
    assert cost.at(5.0 + HALF_LIFE) == pytest.approx(1.0 + 999.0 / 2)
    assert cost.at(5.0 + 10 * HALF_LIFE) == pytest.approx(1.0 + 999.0 / 1024)
    assert cost.at(5.0 + 20 * 60.0) == pytest.approx(1.001, abs=1e-3)
    robot.until(4 * 60.0)
    assert goal(robot.core, "g4").places == ("c", "d", "a")  # factor 265 when planned
    robot.until(26 * 60.0)
    assert goal(robot.core, "g7").places == ("a", "b", "c")  # the cost has decayed
    assert robot.core.finished


def test_a_route_seen_blocked_again_is_blocked_once_until_seen_again_later():
    robot = Robot("be at c during 00:01:30-00:02:00\n", RING, at=(0.0, 0.0))
    robot.until(5.0)
    for t in (5.0, 5.5, 6.0):  # perception says so on each of its cycles
        robot.core.percept("route-blocked", 10.0, 5.0, t, {"route": ["b", "c"]})
        robot.step()
    assert len(robot.kinds("route-cost")) == 2 and len(robot.kinds("replan")) == 1
    robot.until(20.0)
    robot.core.percept("route-blocked", 10.0, 5.0, 20.0, {"route": ["b", "c"]})
    robot.step()
    assert sorted(c["from"] for c in robot.kinds("route-cost")) == ["b", "b", "c", "c"]  # again
    assert len(robot.kinds("replan")) == 1  # the robot is round by d: nothing to stop


def test_a_percept_naming_no_route_or_door_of_the_network_is_refused():
    robot = Robot("be at c during 00:01:30-00:02:00\n", RING, at=(0.0, 0.0))
    with pytest.raises(ValueError, match=r"route \['a', 'c'\] is no route of the network"):
        robot.core.percept("route-blocked", 5.0, 5.0, 1.0, {"route": ["a", "c"]})
    with pytest.raises(ValueError, match="route 'a-b' is no route of the network"):
        robot.core.percept("route-blocked", 5.0, 5.0, 1.0, {"route": "a-b"})
    with pytest.raises(ValueError, match="door 'd9' is no door of the network"):
        robot.core.percept("door-closed", 5.0, 5.0, 1.0, {"door": "d9", "route": ["a", "b"]})
