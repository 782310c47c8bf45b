"""Advance planning: subgoals and times of arrival worked out by hand on small networks,
the quickest routes and tours checked against networkx and brute force, and every reason
an infeasible mission is refused."""

from __future__ import annotations

import itertools
import math
from itertools import pairwise

import networkx as nx
import numpy as np
import pytest

from ronde.demo import DEMO_BUILDING
from ronde.diagnostics import InvalidInput
from ronde.missions.planner import (
    EXACT_VISITS,
    Infeasible,
    Plan,
    Subgoal,
    SubgoalKind,
    plan_mission,
    profile_time,
    route_between,
    survey_tour,
)
from ronde.missions.taskfile import load_mission, parse_mission
from ronde.motion import MotionOptions
from ronde.places.graph import build_graph
from ronde.places.load import load_network
from ronde.places.model import Place, PlaceNetwork, Route, Surveillance

from helpers import DATA

ROUTE, WAIT, HOLD, VISIT, WATCH = (
    SubgoalKind.route,
    SubgoalKind.wait,
    SubgoalKind.hold,
    SubgoalKind.visit,
    SubgoalKind.watch,
)
# Round numbers for hand computation: at 0.5 m/s a move adds v/a = 2 s to d/v; a turn on
# the spot at pi/4 rad/s adds 1 s to angle / (pi/4): a quarter turn takes 3 s, a full one 9 s.
MOTION = MotionOptions(accel=0.25, turn_speed=45.0, turn_accel=45.0)  # pi/4 rad/s, rad/s^2
TURN = [Surveillance.turn]


def network(
    places: dict[str, Place], routes: list[Route], regions: dict[str, list[str]] | None = None
) -> PlaceNetwork:
    return PlaceNetwork(name="test", places=places, routes=routes, regions=regions or {})


def plan(
    text: str, places: PlaceNetwork, start: str, costs: dict | None = None, t0: float = 0.0
) -> Plan:
    return plan_mission(
        parse_mission(text), places, build_graph(places), start, MOTION, t0=t0, costs=costs
    )


def reasons(text: str, places: PlaceNetwork, start: str) -> list[str]:
    with pytest.raises(Infeasible) as caught:
        plan(text, places, start)
    return caught.value.reasons


# An L: a (0,0) -> b (4,0) -> c (4,3), c facing north; and a slow diagonal a - c.
ELL = network(
    {
        "a": Place(x=0, y=0),
        "b": Place(x=4, y=0),
        "c": Place(x=4, y=3, heading=90),
    },
    [
        Route(from_="a", to="b", speed=0.5),
        Route(from_="b", to="c", speed=0.5),
        Route(from_="a", to="c", speed=0.25),
    ],
)
A_B = 4 / 0.5 + 0.5 / 0.25  # 10 s
QUARTER_TURN = (math.pi / 2) / (math.pi / 4) + 1  # 3 s
B_C = 3 / 0.5 + 0.5 / 0.25  # 8 s

# A 2 m square s, p, q, r (counter-clockwise from the origin); p and r are surveyed by
# turning; the side r - s is slow.
SQUARE = network(
    {
        "s": Place(x=0, y=0),
        "p": Place(x=2, y=0, surveillance=TURN),
        "q": Place(x=2, y=2),
        "r": Place(x=0, y=2, surveillance=TURN),
    },
    [
        Route(from_="s", to="p", speed=0.5),
        Route(from_="p", to="q", speed=0.5),
        Route(from_="q", to="r", speed=0.5),
        Route(from_="r", to="s", speed=0.25),
    ],
    {"square": ["p", "q", "r"], "corner": ["s"]},
)
SIDE = 2 / 0.5 + 0.5 / 0.25  # 6 s
FULL_TURN = (2 * math.pi) / (math.pi / 4) + 1  # 9 s


def test_profile_time_trapezoid_and_triangle() -> None:
    assert profile_time(4.0, 0.5, 0.25) == pytest.approx(10.0)  # reaches 0.5 m/s after 1 m
    assert profile_time(1.0, 0.5, 0.25) == pytest.approx(4.0)  # just reaches it
    assert profile_time(0.25, 0.5, 0.25) == pytest.approx(2.0)  # 2 sqrt(d/a): never does
    assert profile_time(0.0, 0.5, 0.25) == 0.0


def test_be_at_routes_waits_then_holds() -> None:
    result = plan("be at c during 00:00:30-00:01:00", ELL, "a")
    arrival = A_B + QUARTER_TURN + B_C
    assert arrival == pytest.approx(21.0)
    assert result == Plan(
        subgoals=(
            Subgoal("t1", ROUTE, ("a", "b", "c"), 0.0, pytest.approx(arrival), 7.0),
            Subgoal("t1", WAIT, ("c",), pytest.approx(arrival), 30.0),
            Subgoal("t1", HOLD, ("c",), 30.0, 60.0),
        ),
        distance=7.0,
        duration=60.0,
        start_place="a",
    )


def test_the_robot_turns_from_its_start_heading_and_to_the_place_heading() -> None:
    facing_west = network(
        {**ELL.places, "a": Place(x=0, y=0, heading=180)}, ELL.routes, ELL.regions
    )
    half_turn = math.pi / (math.pi / 4) + 1  # 5 s
    (route, *_) = plan("be at c during +1m-+2m", facing_west, "a").subgoals
    assert route.end == pytest.approx(half_turn + A_B + QUARTER_TURN + B_C)
    # going back to a: a half turn at c (from north to south), then a quarter turn at b
    (_, _, _, back, *_) = plan("be at c during +1m-+2m\nbe at a during +3m-+4m", ELL, "a").subgoals
    assert back.places == ("c", "b", "a")
    assert back.end - back.start == pytest.approx(half_turn + B_C + QUARTER_TURN + A_B)


def test_a_route_too_short_to_reach_its_speed() -> None:
    short = network(
        {"a": Place(x=0, y=0), "b": Place(x=0.5, y=0)}, [Route(from_="a", to="b", speed=0.5)]
    )
    (route, *_) = plan("be at b during +1m-+2m", short, "a").subgoals
    assert route.end == pytest.approx(2 * math.sqrt(0.5 / 0.25))


def test_a_place_that_cannot_be_reached_in_time() -> None:
    assert reasons("be at c during 00:00:20-00:01:00", ELL, "a") == [
        "t1: c cannot be reached before 00:00:20: earliest arrival 00:00:21"
    ]


def test_costs_make_a_route_expensive_and_the_plan_takes_a_detour() -> None:
    (route, *_) = plan("be at c during +1m-+2m", ELL, "a", costs={("a", "b"): 3.0}).subgoals
    assert route.places == ("a", "c")
    assert route.distance == 5.0
    # 5 m at 0.25 m/s, then a turn from the diagonal's heading to c's (north)
    diagonal = math.atan2(3, 4)
    turn = (math.pi / 2 - diagonal) / (math.pi / 4) + 1
    assert route.end == pytest.approx(5 / 0.25 + 0.25 / 0.25 + turn)


def test_a_cost_factor_multiplies_the_time_of_a_route_still_taken() -> None:
    no_diagonal = network(ELL.places, ELL.routes[:2])
    (route, *_) = plan("be at c during +1m-+2m", no_diagonal, "a", costs={("a", "b"): 2.0}).subgoals
    assert route.places == ("a", "b", "c")
    assert route.end == pytest.approx(2 * A_B + QUARTER_TURN + B_C)


def test_route_between() -> None:
    graph = build_graph(ELL)
    assert route_between(graph, "a", "c") == (["a", "b", "c"], 7.0, 14.0)
    assert route_between(graph, "a", "c", {("b", "c"): 2.0}) == (["a", "c"], 5.0, 20.0)
    assert route_between(graph, "c", "c") == (["c"], 0.0, 0.0)


def test_no_route() -> None:
    dead_end = network(
        {"a": Place(x=0, y=0), "b": Place(x=1, y=0)}, [Route(from_="a", to="b", oneway=True)]
    )
    with pytest.raises(Infeasible, match=r"^no route from b to a$"):
        route_between(build_graph(dead_end), "b", "a")
    assert reasons("be at a during +1m-+2m", dead_end, "b") == ["t1: no route from b to a"]


def test_cost_factors_must_be_positive() -> None:
    for factor in (0.0, -1.0, math.inf, math.nan):
        with pytest.raises(ValueError, match="cost factor of a -> b must be positive"):
            route_between(build_graph(ELL), "a", "c", {("a", "b"): factor})


def random_network(seed: int, count: int = 30) -> tuple[PlaceNetwork, dict]:
    """Random places on a two-way ring, with chords (some one-way) between them, random
    speeds and declared lengths both shorter and longer than the straight line; and random
    cost factors."""
    rng = np.random.default_rng(seed)
    names = [f"n{i}" for i in range(count)]
    places = {
        name: Place(x=float(x), y=float(y))
        for name, (x, y) in zip(names, rng.uniform(0, 20, (count, 2)), strict=True)
    }
    pairs = {(names[i], names[(i + 1) % count]) for i in range(count)}
    while len(pairs) < 3 * count:
        i, j = rng.choice(count, 2, replace=False)
        if (names[j], names[i]) not in pairs:
            pairs.add((names[i], names[j]))
    ring = {(names[i], names[(i + 1) % count]) for i in range(count)}
    routes = []
    for a, b in sorted(pairs):
        straight = math.dist((places[a].x, places[a].y), (places[b].x, places[b].y))
        routes.append(
            Route(
                from_=a,
                to=b,
                speed=float(rng.uniform(0.2, 1.0)),
                length=float(straight * rng.uniform(0.8, 1.5)),
                oneway=(a, b) not in ring and bool(rng.random() < 0.3),
            )
        )
    edges = [(r.from_, r.to) for r in routes]
    costs = {edges[i]: float(rng.uniform(0.5, 5.0)) for i in rng.choice(len(edges), 10)}
    return network(places, routes), costs


@pytest.mark.parametrize("seed", range(10))
def test_routes_are_the_quickest(seed: int) -> None:
    places, costs = random_network(seed)
    graph = build_graph(places)

    def weight(a: str, b: str, data: dict) -> float:
        return data["time"] * costs.get((a, b), 1.0)

    for a, b in itertools.product(["n0", "n7", "n13"], ["n3", "n21", "n29"]):
        route, length, time = route_between(graph, a, b, costs)
        assert time == pytest.approx(nx.dijkstra_path_length(graph, a, b, weight=weight))
        assert (route[0], route[-1]) == (a, b)
        assert length == pytest.approx(sum(graph[u][v]["length"] for u, v in pairwise(route)))


def test_overlapping_holds_at_different_places() -> None:
    text = "be at p during 00:00:10-00:01:00\nbe at q during 00:00:30-00:02:00\n"
    assert reasons(text, SQUARE, "s") == [
        "t1 and t2 overlap: the robot cannot be at p during 00:00:10-00:01:00"
        " and at q during 00:00:30-00:02:00",
        # and, leaving p at 00:01:00: a quarter turn and a side
        "t2: q cannot be reached before 00:00:30: earliest arrival 00:01:09",
    ]


def test_overlapping_holds_at_the_same_place_are_one_long_hold() -> None:
    result = plan("be at p during 00:00:10-00:01:00\nbe at p during 00:00:30-00:02:00", SQUARE, "s")
    assert [(g.task, g.kind, g.start, g.end) for g in result.subgoals[1:]] == [
        ("t1", WAIT, pytest.approx(SIDE), 10.0),
        ("t1", HOLD, 10.0, 60.0),
        ("t2", HOLD, 60.0, 120.0),
    ]


def test_a_place_reached_late_is_refused_even_if_the_robot_stays_there() -> None:
    text = "be at p during 00:00:01-00:00:30\nbe at p during 00:00:20-00:01:00"
    assert reasons(text, SQUARE, "s") == [
        "t1: p cannot be reached before 00:00:01: earliest arrival 00:00:06"
    ]


def test_survey_visits_every_place_of_the_region_in_the_quickest_order() -> None:
    result = plan("survey square during 00:00:10-00:01:00", SQUARE, "s")
    expected = [
        (ROUTE, ("s", "p"), 0.0, SIDE),
        (WAIT, ("p",), SIDE, 10.0),  # early: the first visit waits for the window
        (VISIT, ("p",), 10.0, 10.0 + FULL_TURN),
        (ROUTE, ("p", "q"), 19.0, 19.0 + QUARTER_TURN + SIDE),
        (VISIT, ("q",), 28.0, 28.0),  # not surveyed by turning
        (ROUTE, ("q", "r"), 28.0, 28.0 + QUARTER_TURN + SIDE),
        (VISIT, ("r",), 37.0, 37.0 + FULL_TURN),
    ]
    assert [(g.kind, g.places, g.start, g.end) for g in result.subgoals] == [
        (kind, places, pytest.approx(start), pytest.approx(end))
        for kind, places, start, end in expected
    ]
    assert {g.region for g in result.subgoals if g.kind is VISIT} == {"square"}
    assert (result.distance, result.duration) == (6.0, pytest.approx(46.0))


def test_a_survey_that_cannot_end_in_its_window() -> None:
    assert reasons("survey square during 00:00:10-00:00:40", SQUARE, "s") == [
        "t1: square cannot be surveyed by 00:00:40: the last visit, at r, ends at 00:00:46,"
        " 6 s late"
    ]


def test_a_survey_from_inside_its_region_starts_where_the_robot_is() -> None:
    (visit, route, *_) = plan("survey square during +0s-+2m", SQUARE, "p").subgoals
    assert (visit.kind, visit.places, visit.start, visit.end) == (VISIT, ("p",), 0.0, FULL_TURN)
    assert route.places == ("p", "q")


def test_a_survey_inside_a_hold_elsewhere() -> None:
    text = "be at q during 00:00:20-00:05:00\nsurvey corner during 00:01:00-00:02:00\n"
    # leaving q at 00:05:00 facing north: a half turn, a side, a quarter turn, a side
    assert reasons(text, SQUARE, "s") == [
        "t1 and t2 overlap: the robot cannot survey corner during 00:01:00-00:02:00"
        " while at q during 00:00:20-00:05:00",
        "t2: corner cannot be surveyed by 00:02:00: the last visit, at s, ends at 00:05:20,"
        " 200 s late",
    ]


def test_every_reason_is_reported() -> None:
    text = (
        "be at p during 00:00:05-00:01:00\n"
        "survey square during 00:01:00-00:01:10\n"
        "be at c during 00:10:00-00:11:00\n"
    )
    with pytest.raises(InvalidInput, match="unknown place 'c'"):
        plan(text, SQUARE, "s")
    # the survey starts at p at 00:01:00: p (9 s), a quarter turn and a side to q, the
    # same to r (9 s)
    assert reasons(text.replace(" c ", " s "), SQUARE, "s") == [
        "t1: p cannot be reached before 00:00:05: earliest arrival 00:00:06",
        "t2: square cannot be surveyed by 00:01:10: the last visit, at r, ends at 00:01:36,"
        " 26 s late",
    ]


def test_an_unknown_start() -> None:
    with pytest.raises(Infeasible, match="start place x is not in test"):
        plan("be at p during +1m-+2m", SQUARE, "x")


def test_signal_tasks_are_watches_alongside_that_do_not_move_the_robot() -> None:
    text = "be at p during 00:00:10-00:01:00\nsignal intruder within square during +5s-+5m\n"
    result = plan(text, SQUARE, "s")
    assert [(g.task, g.kind, g.start) for g in result.subgoals] == [
        ("t1", ROUTE, 0.0),
        ("t2", WATCH, 5.0),
        ("t1", WAIT, pytest.approx(SIDE)),
        ("t1", HOLD, 10.0),
    ]
    watch = result.subgoals[1]
    assert (watch.places, watch.end, watch.region, watch.distance) == (
        ("p", "q", "r"),
        300.0,
        "square",
        0.0,
    )
    assert result.duration == 300.0


def test_tasks_run_in_order_of_their_window_not_of_the_file() -> None:
    result = plan("be at q during +2m-+3m\nbe at p during +10s-+1m", SQUARE, "s")
    assert [g.task for g in result.subgoals if g.kind is HOLD] == ["t2", "t1"]


def test_planning_from_a_later_time() -> None:
    (route, *_) = plan("be at p during +5m-+6m", SQUARE, "s", t0=100.0).subgoals
    assert (route.start, route.end) == (100.0, pytest.approx(100.0 + SIDE))


def tour_time(graph: nx.DiGraph, start: str, order: list[str]) -> float:
    return sum(
        nx.dijkstra_path_length(graph, a, b, weight="time") for a, b in pairwise([start, *order])
    )


@pytest.mark.parametrize("seed", range(12))
def test_survey_tours_of_six_places_are_optimal(seed: int) -> None:
    places, _ = random_network(seed, count=20)
    graph = build_graph(places)
    rng = np.random.default_rng(seed)
    start, *region = [f"n{i}" for i in rng.choice(20, 7, replace=False)]
    order = survey_tour(graph, start, region)
    assert sorted(order) == sorted(region)
    best = min(tour_time(graph, start, list(p)) for p in itertools.permutations(region))
    assert tour_time(graph, start, order) == pytest.approx(best)


def test_survey_tours_of_many_places_are_short() -> None:
    """Along a corridor, from 0: one place 2 m east and more than EXACT_VISITS west, the
    nearest 1 m away. The nearest-neighbour path sweeps west first and comes all the way
    back; the quickest goes east first, then sweeps west once."""
    west = [-1.0] + [-3.5 - 0.5 * i for i in range(EXACT_VISITS)]
    positions = {"start": 0.0, "east": 2.0} | {f"w{i}": x for i, x in enumerate(west)}
    along = sorted(positions, key=positions.get)
    corridor = network(
        {name: Place(x=x, y=0) for name, x in positions.items()},
        [Route(from_=a, to=b) for a, b in pairwise(along)],
    )
    region = [name for name in positions if name != "start"]
    order = survey_tour(build_graph(corridor), "start", region)
    assert order == ["east", *(f"w{i}" for i in range(len(west)))]


def test_survey_tour_from_inside_the_region() -> None:
    # from s: p is 4 s away, r 8 s (the slow side); each place once
    assert survey_tour(build_graph(SQUARE), "s", ["r", "q", "p", "s", "q"]) == ["s", "p", "q", "r"]


def test_the_demo_patrol() -> None:
    places = load_network(DEMO_BUILDING)
    graph = build_graph(places)
    mission = load_mission(DATA / "missions" / "patrol.mission")
    result = plan_mission(mission, places, graph, "corridor-1")
    positional = [g for g in result.subgoals if g.kind is not WATCH]
    for before, after in pairwise(positional):
        assert before.end == pytest.approx(after.start)
    for route in (g for g in positional if g.kind is ROUTE):
        assert all(graph.has_edge(a, b) for a, b in pairwise(route.places))
    visited = {g.places[0] for g in positional if g.kind is VISIT}
    assert visited == set(places.regions["east-wing"])
    assert positional[-1] == Subgoal("t4", HOLD, ("dock",), 540.0, 600.0)
    assert result.distance == pytest.approx(sum(g.distance for g in positional))


def test_the_demo_mission_that_asks_too_much() -> None:
    places = load_network(DEMO_BUILDING)
    mission = load_mission(DATA / "missions" / "late.mission")
    with pytest.raises(Infeasible) as caught:
        plan_mission(mission, places, build_graph(places), "corridor-1")
    assert caught.value.reasons == [
        "t1 and t2 overlap: the robot cannot be at robotics-door during 00:00:10-00:02:00"
        " and at dock during 00:01:00-00:03:00",
        "t1: robotics-door cannot be reached before 00:00:10: earliest arrival 00:00:31",
        "t2: dock cannot be reached before 00:01:00: earliest arrival 00:03:01",
        "t3: east-wing cannot be surveyed by 00:04:00: the last visit, at lab-vision,"
        " ends at 00:05:33, 93 s late",
    ]
