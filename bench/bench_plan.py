"""Advance planning at scale: 50 tasks on a 10,000-place network in at most 0.5 s.

The network is a 100 x 100 grid of places 2 m apart joined by two-way routes, with regions
of 8 places (2 x 4 blocks). The mission alternates be-at and survey tasks at random places
and regions, with windows generous enough for any of them. `plan_mission` is timed five
times (best and median). For comparison, one survey is planned the naive way, with
networkx's traveling_salesman_problem over the whole graph, which first computes the
quickest route between every pair of places: it runs in a child process with a time limit
and, if it does not finish on the 10,000-place grid, on a 2,500-place one.

    python bench/bench_plan.py
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import time

import networkx as nx
import numpy as np

from ronde.missions.planner import plan_mission, survey_tour
from ronde.missions.taskfile import parse_mission
from ronde.missions.times import format_time
from ronde.places.graph import build_graph
from ronde.places.model import Place, PlaceNetwork, Route

SIDE = 100  # places along each side of the grid
SMALL_SIDE = 50  # the grid the naive survey falls back to
SPACING = 2.0  # m between neighbouring places
SPEED = 0.5  # m/s on every route
REGIONS = 40
TASKS = 50
SLOT = 3000  # s of the mission per task
TRAVEL = 2400  # s of each slot to get there (more than any route takes), then the window
SEED = 7
RUNS = 5
TARGET = 0.5  # s for the whole mission
NAIVE_LIMIT = 20.0  # s allowed for the naive survey on the full grid
SMALL_LIMIT = 300.0  # s allowed for it on the small grid (it takes about a minute)
NAIVE_MEMORY = 8 * 1024**3  # bytes the naive survey may use


def name(i: int, j: int) -> str:
    return f"p{i:03d}-{j:03d}"


def grid_network(side: int, seed: int = SEED) -> PlaceNetwork:
    """A side x side grid of places, two-way routes between neighbours, 2 x 4 regions."""
    places = {
        name(i, j): Place(x=i * SPACING, y=j * SPACING) for i in range(side) for j in range(side)
    }
    routes = [
        Route(from_=name(i, j), to=name(i + di, j + dj), speed=SPEED)
        for i in range(side)
        for j in range(side)
        for di, dj in ((1, 0), (0, 1))
        if i + di < side and j + dj < side
    ]
    rng = np.random.default_rng(seed)
    regions = {}
    for index in range(REGIONS):
        i, j = rng.integers(0, side - 2), rng.integers(0, side - 4)
        regions[f"r{index}"] = [name(i + di, j + dj) for di in range(2) for dj in range(4)]
    return PlaceNetwork(name=f"grid-{side}", places=places, routes=routes, regions=regions)


def mission_text(network: PlaceNetwork, seed: int = SEED) -> str:
    """Be-at and survey tasks in turn, at random places and regions, each with the end of
    its slot as its window."""
    rng = np.random.default_rng(seed)
    places, regions = list(network.places), list(network.regions)
    lines = []
    for index in range(TASKS):
        window = f"{format_time(index * SLOT + TRAVEL)}-{format_time((index + 1) * SLOT)}"
        if index % 2:
            lines.append(f"survey {regions[rng.integers(len(regions))]} during {window}")
        else:
            lines.append(f"be at {places[rng.integers(len(places))]} during {window}")
    return "\n".join(lines) + "\n"


def naive_survey(side: int) -> None:
    """In the child process: time one survey by networkx over the whole graph."""
    import resource

    resource.setrlimit(resource.RLIMIT_AS, (NAIVE_MEMORY, NAIVE_MEMORY))
    network = grid_network(side)
    graph = build_graph(network)
    nodes = [name(0, 0), *network.regions["r0"]]
    begin = time.perf_counter()
    nx.approximation.traveling_salesman_problem(
        graph, nodes=nodes, cycle=False, weight="time", method=nx.approximation.greedy_tsp
    )
    print(time.perf_counter() - begin)


def time_naive(side: int, limit: float) -> float | None:
    """Seconds the naive survey took on a side x side grid, None if over `limit` s."""
    command = [sys.executable, __file__, "--naive", str(side)]
    try:
        done = subprocess.run(command, capture_output=True, text=True, timeout=limit)
    except subprocess.TimeoutExpired:
        return None
    if done.returncode != 0:
        tail = done.stderr.strip().splitlines()[-1:] or [f"exit {done.returncode}"]
        print(f"  naive survey on {side * side} places failed: {tail[0]}")
        return None
    return float(done.stdout)


def time_ours(side: int) -> float:
    """Seconds survey_tour takes for the same survey as the naive one, best of RUNS."""
    network = grid_network(side)
    graph = build_graph(network)
    times = []
    for _ in range(RUNS):
        begin = time.perf_counter()
        survey_tour(graph, name(0, 0), network.regions["r0"])
        times.append(time.perf_counter() - begin)
    return min(times)


def main() -> None:
    network = grid_network(SIDE)
    graph = build_graph(network)
    mission = parse_mission(mission_text(network), "bench")
    start = name(0, 0)
    times = []
    for _ in range(RUNS):
        begin = time.perf_counter()
        plan = plan_mission(mission, network, graph, start)
        times.append(time.perf_counter() - begin)
    best, median = min(times), statistics.median(times)
    print(
        f"plan_mission: {TASKS} tasks on {graph.number_of_nodes()} places,"
        f" {graph.number_of_edges()} one-way edges"
    )
    print(
        f"  {len(plan.subgoals)} subgoals, {plan.distance:.0f} m, ends {format_time(plan.duration)}"
    )
    print(f"  best {best * 1000:.0f} ms, median {median * 1000:.0f} ms of {RUNS} runs")
    verdict = "met" if best <= TARGET else "MISSED"
    print(f"  target <= {TARGET * 1000:.0f} ms: {verdict}")

    print("one survey (8 places), networkx traveling_salesman_problem over the whole graph:")
    side, limit = SIDE, NAIVE_LIMIT
    naive = time_naive(side, limit)
    if naive is None:
        print(
            f"  not done within {limit:.0f} s on {SIDE * SIDE} places;"
            f" timing it on {SMALL_SIDE * SMALL_SIDE} places instead"
        )
        side, limit = SMALL_SIDE, SMALL_LIMIT
        naive = time_naive(side, limit)
    ours = time_ours(side)
    print(f"  on {side * side} places: survey_tour {ours * 1000:.1f} ms", end="")
    if naive is None:
        print(f", naive not done within {limit:.0f} s")
        return
    print(f", naive {naive:.1f} s: {naive / ours:.0f} times slower")


if __name__ == "__main__":
    if sys.argv[1:2] == ["--naive"]:
        naive_survey(int(sys.argv[2]))
    else:
        main()
