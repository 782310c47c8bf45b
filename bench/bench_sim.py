"""Sim-alone real-time factor with sonars on, beside the bare pymunk world in the same run.

Run: .venv/bin/python bench/bench_sim.py
The robot turns in place and drives short arcs in the robotics lab of the demo building
(no collisions), its wheel orders renewed every 80 ms tick as the vehicle would.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable

from ronde.demo import DEMO_BUILDING
from ronde.places.load import load_network
from ronde.robot import RobotConfig
from ronde.sim.core import SimConfig, SimCore
from ronde.sim.world import World

SIM_SECONDS = 120.0


def _orders(t: float) -> tuple[float, float]:
    """Gentle arcs alternating direction every 10 s, inside the lab."""
    turn = 0.25 if int(t // 10) % 2 == 0 else -0.25
    return 0.05 - turn, 0.05 + turn


def bench_core(sonars: bool) -> float:
    """The real-time factor of SimCore on the drive."""
    return SIM_SECONDS / _drive(sonars, time.perf_counter)


def cpu_per_tick(sonars: bool) -> float:
    """SimCore's CPU on the drive, in microseconds a tick (robust to others' load where
    the factor is not)."""
    ticks = round(SIM_SECONDS / SimConfig().tick)
    return _drive(sonars, time.process_time) / ticks * 1e6


def _drive(sonars: bool, clock: Callable[[], float]) -> float:
    """The seconds on `clock` that SimCore takes over the drive."""
    network = load_network(DEMO_BUILDING)
    config = SimConfig(sonars_on=sonars, beacons_on=sonars)
    core = SimCore(network, RobotConfig(), start=(7.5, 3.0, 0.0), seed=1, config=config)
    start = clock()
    while core.t < SIM_SECONDS:
        core.set_motors(*_orders(core.t))
        core.tick()
    return clock() - start


def bench_world() -> float:
    """The pymunk space alone: the same body and walls, velocity set each 4 ms step."""
    network = load_network(DEMO_BUILDING)
    world = World(network)
    body = world.add_robot(RobotConfig(), (7.5, 3.0, 0.0))
    dt, t = 0.004, 0.0
    start = time.perf_counter()
    while t < SIM_SECONDS:
        left, right = _orders(t)
        v, omega = (left + right) / 2, (right - left) / 0.6
        body.velocity = (v * math.cos(body.angle), v * math.sin(body.angle))
        body.angular_velocity = omega
        world.step(dt)
        t += dt
    return SIM_SECONDS / (time.perf_counter() - start)


def main() -> None:
    world = bench_world()
    quiet = bench_core(sonars=False)
    full = bench_core(sonars=True)
    print(f"sim real-time factor over {SIM_SECONDS:g} sim s in the demo building")
    print(f"  pymunk world alone:               {world:8.0f} x")
    print(
        f"  SimCore, sonars and beacons off:   {quiet:8.0f} x  ({quiet / world:.2f} of the world)"
    )
    print(f"  SimCore, sonars and beacons on:    {full:8.0f} x  ({full / world:.2f} of the world)")
    print("SimCore's CPU a tick (best of 3)")
    for sonars in (False, True):
        cpu = min(cpu_per_tick(sonars) for _ in range(3))
        print(f"  sonars and beacons {'on: ' if sonars else 'off:'}           {cpu:8.1f} us")


if __name__ == "__main__":
    main()
