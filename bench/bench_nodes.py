"""Vehicle command round trip over zenoh against a raw zenoh get(), and each node's peak memory.

Run: .venv/bin/python bench/bench_nodes.py
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import time
from pathlib import Path

from ronde.bus import peer_options
from ronde.launch import Launch
from ronde.node import Node

HERE = Path(__file__).parent
ARENA = HERE.parent / "tests" / "data" / "robot" / "arena.yaml"
ROUNDS = 2000


def _round_trip(node: Node, key: str, payload: bytes) -> float:
    start = time.perf_counter()
    replies = node.get(key, payload, timeout=1.0)
    assert replies, f"no reply on {key}"
    return time.perf_counter() - start


def _round_trips(node: Node, keys: tuple[str, str], payload: bytes) -> tuple[list, list]:
    """Round trips to both keys, alternated, so that both see the same load on the machine
    (the sim and the vehicle ticking in lockstep meanwhile)."""
    for key in keys:
        for _ in range(200):
            if node.get(key, payload, timeout=1.0):
                break
            time.sleep(0.05)
    first, second = [], []
    for _ in range(ROUNDS):
        first.append(_round_trip(node, keys[0], payload))
        second.append(_round_trip(node, keys[1], payload))
    return first, second


def _peak_rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def _summary(times: list[float]) -> tuple[float, float]:
    ordered = sorted(times)
    return statistics.median(ordered) * 1e6, ordered[int(0.99 * len(ordered))] * 1e6


def _measure(external: bool) -> tuple[list, list, dict[str, float]]:
    """Raw and vehicle round trips, and each node's peak memory: the controller a
    stand-alone `ronde vehicle` beside a lockstep sim (`external`), or hosted by a sim paced
    at real time."""
    sim = ["sim", "--places", str(ARENA), "--start", "centre"]
    with Launch() as launch:
        if external:
            launch.start("sim", [*sim, "--vehicle", "external"], hub=True)
            launch.start("vehicle", ["vehicle"])
        else:
            launch.start("sim", [*sim, "--realtime", "1"], hub=True)
        trivial = subprocess.Popen(
            [sys.executable, str(HERE / "trivial_queryable.py"), launch.hub, "bench/trivial"]
        )
        try:
            with Node("bench", "r1", peer_options(connect=(launch.hub,))) as node:
                keys = ("bench/trivial", node.keys.cmd)
                raw, vehicle = _round_trips(node, keys, b"GetEstSpeed")
            time.sleep(1.0)
            memory = {name: _peak_rss_mb(p.pid) for name, p in launch.processes.items()}
        finally:
            trivial.terminate()
            trivial.wait()
    return raw, vehicle, memory


def main() -> None:
    row = "  {:40s} median {:7.1f} us  p99 {:7.1f} us"
    for external, how in ((True, "ronde vehicle beside a lockstep sim"), (False, "hosted")):
        raw, vehicle, memory = _measure(external)
        raw_median, raw_p99 = _summary(raw)
        median, p99 = _summary(vehicle)
        print(
            f"command round trip over zenoh, {ROUNDS} GetEstSpeed queries each, alternated "
            f"(vehicle controller: {how})"
        )
        print(row.format("raw zenoh get() on a trivial queryable:", raw_median, raw_p99))
        print(row.format("vehicle/cmd queryable:", median, p99))
        print(
            f"  ratio vehicle/raw: median {median / raw_median:.2f}x (target <= 1.3x), "
            f"p99 {p99 / raw_p99:.2f}x"
        )
        print("  peak memory (VmHWM) of each node process")
        for name, mb in memory.items():
            print(f"    {name:8s} {mb:6.1f} MB")


if __name__ == "__main__":
    main()
