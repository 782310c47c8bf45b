"""Supervisor event-to-command latency with the rule base holding over 1,000 facts.

Run: .venv/bin/python bench/bench_supervisor.py
A 15 x 15 grid of places (225 places, 840 directed routes) and a mission of 15 watches and
25 be-at tasks fill the rule base; the real sim, vehicle and supervisor cores then fly it in
one process.
Timed: each supervisor step that turns an event (a behaviour ending, a goal's time
coming) into new vehicle commands, from the observation in to the commands out. The
target is a median of at most 2 ms.
"""

from __future__ import annotations

import statistics
import time

import msgspec

from ronde.missions.planner import plan_mission
from ronde.missions.taskfile import parse_mission
from ronde.missions.times import format_time
from ronde.places.graph import build_graph
from ronde.places.model import PlaceNetwork
from ronde.robot import RobotConfig
from ronde.sim.core import SimConfig, SimCore
from ronde.supervisor.behaviours import Observation
from ronde.supervisor.core import SupervisorCore
from ronde.vehicle.core import VehicleCore

SIDE, SPACING = 15, 3.0
SIM_SECONDS = 900.0


def grid() -> PlaceNetwork:
    places = {
        f"p{i}-{j}": {"x": i * SPACING, "y": j * SPACING} for i in range(SIDE) for j in range(SIDE)
    }
    routes = [
        {"from": f"p{i}-{j}", "to": f"p{i + 1}-{j}"} for i in range(SIDE - 1) for j in range(SIDE)
    ]
    routes += [
        {"from": f"p{i}-{j}", "to": f"p{i}-{j + 1}"} for i in range(SIDE) for j in range(SIDE - 1)
    ]
    regions = {f"block{k}": [f"p{k}-{j}" for j in range(3)] for k in range(SIDE)}
    data = {"name": "grid", "places": places, "routes": routes, "regions": regions}
    return msgspec.convert(data, PlaceNetwork)


def mission_text() -> str:
    lines = [f"signal intruder within block{k} during 00:00:00-00:15:00" for k in range(SIDE)]
    edge = [f"p{k}-0" for k in range(1, SIDE)] + [f"p{SIDE - 1}-{k}" for k in range(1, 12)]
    lines += [
        f"be at {place} during {format_time(30 * k)}-{format_time(30 * k + 5)}"
        for k, place in enumerate(edge, start=1)
    ]
    return "\n".join(lines)


def main() -> None:
    network = grid()
    graph = build_graph(network)
    mission = parse_mission(mission_text())
    plan = plan_mission(mission, network, graph, "p0-0")
    supervisor = SupervisorCore(network, graph, mission, plan)
    facts = len(list(supervisor._rules.env.facts()))
    sim = SimCore(
        network,
        RobotConfig(),
        start=(0.0, 0.0, 0.0),
        seed=0,
        config=SimConfig(sonars_on=False, beacons_on=False),
    )
    vehicle = VehicleCore(RobotConfig(), pose=(0.0, 0.0, 0.0))
    vehicle.step(sim.tick().encoders)
    latencies, quiet = [], []
    while sim.t < SIM_SECONDS and not supervisor.finished:
        out = sim.tick()
        motors, pose = vehicle.step(out.encoders)
        sim.set_motors(motors.left, motors.right)
        start = time.perf_counter()
        step = supervisor.step(Observation.from_pose(pose))
        elapsed = time.perf_counter() - start
        changed = any(event.kind == "goal" for event in step.events)
        (latencies if changed and step.commands else quiet).append(elapsed)
        for command in step.commands:
            vehicle.command(command)
    done = sum(goal.verdict == "done" for goal in supervisor.goals())
    print(
        f"supervisor with {facts} facts, {len(supervisor.goals())} goals ({done} done) "
        f"over {sim.t:.0f} sim s"
    )
    for name, values in (("event to command", latencies), ("quiet step", quiet)):
        ordered = sorted(values)
        print(
            f"  {name:17s} n={len(values):5d}  median {statistics.median(ordered) * 1e3:6.3f} ms"
            f"  p99 {ordered[int(0.99 * len(ordered))] * 1e3:6.3f} ms"
            f"  max {ordered[-1] * 1e3:6.3f} ms"
        )
    print("  target: event to command median <= 2 ms")


if __name__ == "__main__":
    main()
