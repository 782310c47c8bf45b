"""The geometry checks on the largest building a file may hold, against reading it.

The building is a grid of 4 m square rooms, a place at each centre, walls between rooms
with a 1.6 m opening on each side, a two-way route through each opening (every other one
clothoid, so that clothoid routes meet at corners the robot cuts), written out as YAML
just under the loader's size limit. The load `ronde check` does (`parse_network` with the
driving checks: read, structure, connectivity, geometry, what the supervisor can drive) is
timed against the geometry and driving checks alone on the same network, best of three;
the checks should cost a fraction of the reading.

    python bench/bench_check.py
"""

from __future__ import annotations

import time

from ronde.places.geometry import geometry_faults
from ronde.places.load import MAX_BYTES, parse_network
from ronde.places.model import PlaceNetwork
from ronde.robot import RobotConfig
from ronde.supervisor.drivable import driving_faults

ROOM = 4.0  # m, each room's side
OPENING = 1.6  # m, the gap in each wall between two rooms
RUNS = 3
TARGET = 0.2  # the checks' time as a fraction of the whole load's, at most
CHECKS = (geometry_faults, driving_faults)


def building(side: int) -> str:
    """The YAML of a side x side grid of rooms."""
    lines = ["name: grid", "places:"]
    lines += [
        f"  r{i}-{j}: {{x: {(i + 0.5) * ROOM}, y: {(j + 0.5) * ROOM}}}"
        for i in range(side)
        for j in range(side)
    ]
    lines.append("routes:")
    for i in range(side):
        for j in range(side):
            for di, dj in ((1, 0), (0, 1)):
                if i + di < side and j + dj < side:
                    procedure = "clothoid" if (i + j) % 2 else "straight"
                    lines.append(
                        f"  - {{from: r{i}-{j}, to: r{i + di}-{j + dj}, procedure: {procedure}}}"
                    )
    lines.append("walls:")
    far = side * ROOM
    lines.append(f"  - [[0, 0], [{far}, 0], [{far}, {far}], [0, {far}], [0, 0]]")
    gap = (ROOM - OPENING) / 2
    for k in range(1, side):
        line = k * ROOM
        for m in range(side):
            low, high = m * ROOM, (m + 1) * ROOM
            lines.append(f"  - [[{line}, {low}], [{line}, {low + gap}]]")
            lines.append(f"  - [[{line}, {high - gap}], [{line}, {high}]]")
            lines.append(f"  - [[{low}, {line}], [{low + gap}, {line}]]")
            lines.append(f"  - [[{high - gap}, {line}], [{high}, {line}]]")
    return "\n".join(lines) + "\n"


def largest() -> tuple[int, str]:
    """The largest grid whose file fits the loader's limit."""
    side = 2
    while len(building(side + 1).encode()) <= MAX_BYTES:
        side += 1
    return side, building(side)


def checks(network: PlaceNetwork) -> int:
    """The geometry and driving checks of a loaded network: how many faults they find."""
    robot = RobotConfig()
    return sum(len(check(network, robot, lambda field: 1)) for check in CHECKS)


def best(action: object) -> float:
    times = []
    for _ in range(RUNS):
        start = time.perf_counter()
        action()  # type: ignore[operator]
        times.append(time.perf_counter() - start)
    return min(times)


def main() -> None:
    side, text = largest()
    network = parse_network(text, "grid.yaml", (driving_faults,))
    faults = checks(network)
    load = best(lambda: parse_network(text, "grid.yaml", (driving_faults,)))
    alone = best(lambda: checks(network))
    print(
        f"building: {side} x {side} rooms, {len(network.places)} places,"
        f" {len(network.routes)} routes, {sum(len(w) - 1 for w in network.walls)} wall pieces,"
        f" {len(text.encode()) / 1024:.0f} KiB; faults found: {faults}"
    )
    print(f"parse_network with the driving checks: {load:.2f} s (best of {RUNS})")
    print(f"geometry and driving checks alone:     {alone:.2f} s (best of {RUNS})")
    ratio = alone / load
    verdict = "ok" if ratio <= TARGET else "OVER TARGET"
    print(f"checks / whole load: {ratio:.2f} (target <= {TARGET}): {verdict}")


if __name__ == "__main__":
    main()
