"""Real-time factor of whole runs, measured from outside: the demo beside the sim alone in
the same bench run, and three and ten robots each flying the night round in its own copy
of the demo building; with the start-up and exit latencies, the lockstep deliveries per
simulated second, each process's CPU per tick and its peak memory (VmHWM, read from
/proc as the command runs, of the command's process and of every process under it).

Run: .venv/bin/python bench/bench_run.py [--repeat N]
A factor is simulated seconds over wall seconds from the command's start to its exit,
process start-up included. The first tick is timed from the command's start, the exit from
the moment the run saw its sim end. ronde's modules are compiled to bytecode first, as an
installed package has them (an environment with PYTHONDONTWRITEBYTECODE set would have
every start compile them again). Targets: the demo >= 200x and >= 0.4 of the sim alone
(below 150x a defect); three robots >= 80x; ten robots >= 25x; <= 150 MB a process; first
tick within 0.5 s; exit within 0.3 s.
"""

from __future__ import annotations

import argparse
import compileall
import itertools
import json
import os
import select
import statistics
import subprocess
import sys
import tempfile
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

from bench_sim import bench_core

import ronde
from ronde.demo import DEMO_MISSION, DEMO_WORLD
from ronde.recording import read_recording
from ronde.sim.core import DEFAULT_CONFIG

TICK = DEFAULT_CONFIG.tick
TARGETS = {1: 200.0, 3: 80.0, 10: 25.0}
STARTS = ("dock", "corridor-1", "corridor-2", "corridor-3", "corridor-4")
SAMPLE = 0.02  # s between two readings of the processes' peak memories
FIND_EVERY = 5  # samples between two looks for new processes under the command
MEMORY = 150.0  # MB: the most a process may hold at its peak


@dataclass
class Flight:
    """One command, timed from outside."""

    wall: float
    code: int
    report: dict
    run_cpu: float  # the run process's own CPU seconds (its nodes' taken off)
    first_tick: float  # s from the command's start
    exit: float  # s from the run seeing its sim end to the command's exit
    deliveries: Counter[str]
    peaks: dict[str, float] = field(default_factory=dict)  # MB, VmHWM, by process name
    cpu_to_first_tick: float = 0.0  # the command process's CPU seconds by its first tick


def _children() -> dict[int, list[int]]:
    """Every process's children, by parent pid."""
    children: dict[int, list[int]] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            stat = Path(f"/proc/{entry}/stat").read_bytes()
        except OSError:
            continue
        parent = int(stat.rsplit(b")", 1)[1].split()[1])
        children.setdefault(parent, []).append(int(entry))
    return children


def _under(pid: int) -> list[int]:
    """`pid` and every process under it."""
    children, found, todo = _children(), [], [pid]
    while todo:
        found.append(todo.pop())
        todo += children.get(found[-1], [])
    return found


def _peak(pid: int) -> tuple[str, float] | None:
    """A process's name and peak resident memory (VmHWM) in MB; None once it has gone."""
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return None
    fields = dict(line.split(":", 1) for line in status.splitlines() if ":" in line)
    if "VmHWM" not in fields:  # a zombie: its memory is gone
        return None
    return fields["Name"].strip(), int(fields["VmHWM"].split()[0]) / 1024


def _cpu(pid: int) -> float | None:
    """A process's CPU seconds so far (user and system); None once it has gone."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_bytes().rsplit(b")", 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _wait_sampling(
    process: subprocess.Popen[bytes], command: str
) -> tuple[float, int, os.struct_rusage, dict[str, float], list[tuple[float, float]]]:
    """Wait for `process`, reading the peak memory of it and of every process under it
    every SAMPLE s (the last ones, taken up to SAMPLE s before each ended); the wall time
    it exited at, its wait status, resource usage, the peaks by process name (`process`
    named `command`, an unnamed one under it `run`: the child a scenario flies each run
    in) and its CPU seconds as they grew (wall time, CPU)."""
    peaks: dict[int, tuple[str, float]] = {}
    cpu: list[tuple[float, float]] = []
    pids = [process.pid]
    exited = os.pidfd_open(process.pid)
    for sample in itertools.count():
        if sample % FIND_EVERY == 0:
            pids = _under(process.pid)
        used = _cpu(process.pid)
        if used is not None:
            cpu.append((time.time(), used))
        for one in pids:
            peak = _peak(one)
            if peak is not None:
                name = command if one == process.pid else peak[0]
                peaks[one] = ("run" if name == "python" else name, peak[1])
        if select.select([exited], [], [], SAMPLE)[0]:
            end = time.time()
            break
    os.close(exited)
    _, status, usage = os.wait4(process.pid, 0)
    named = {}
    for name, mb in peaks.values():
        while name in named:
            name += "'"
        named[name] = mb
    return end, status, usage, named, cpu


def _deliveries(recording: Path) -> Counter[str]:
    """Messages that crossed between processes, by kind: the sim's batches, the members'
    acknowledgements, and the events, alarms and percepts they also publish (each heard by
    the sim and the run)."""
    counted: Counter[str] = Counter()
    for key, _, _ in read_recording(recording):
        topic = key.split("/", 2)[2]
        if topic.startswith("sim/batch/"):
            counted["batches"] += 1
        elif topic.startswith("sim/ack/"):
            counted["acks"] += 1
        elif topic in ("perception/events", "supervisor/events", "supervisor/alarms"):
            counted["events"] += 2
    return counted


def _fly(args: list[str], report: str) -> Flight:
    """`ronde ARGS --out DIR`, its report at DIR/REPORT."""
    with tempfile.TemporaryDirectory() as out:
        command = [sys.executable, "-m", "ronde", *args, "--out", out]
        start = time.time()
        process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        end, status, usage, peaks, cpu = _wait_sampling(process, args[0])
        process.returncode = os.waitstatus_to_exitcode(status)
        found = json.loads((Path(out) / report).read_text())
        nodes = sum(node["cpu_s"] for node in found["nodes"].values())
        clock = found["clock"]
        recording = Path(out) / report.replace("report.json", "run.mcap")
        return Flight(
            wall=end - start,
            code=process.returncode,
            report=found,
            run_cpu=usage.ru_utime + usage.ru_stime - nodes,
            first_tick=clock["first_tick"] - start,
            exit=end - clock["ended"],
            deliveries=_deliveries(recording),
            peaks=peaks,
            cpu_to_first_tick=max(
                (used for at, used in cpu if at <= clock["first_tick"]), default=0.0
            ),
        )


def _scenario(robots: int, folder: Path) -> Path:
    """A scenario of `robots` robots each flying the demo night round in its own world."""
    mission = "".join(f"        {line}\n" for line in DEMO_MISSION.read_text().splitlines())
    world = "".join(f"  {line}\n" for line in DEMO_WORLD.read_text().splitlines())
    lines = [f"name: {robots} robots on the night round", "places: demo", "robots:"]
    for index in range(robots):
        lines += [f"  - name: r{index + 1}", f"    start: {STARTS[index % len(STARTS)]}"]
        lines += ["    mission: |", mission.rstrip("\n")]
    lines += ["world:", world.rstrip("\n")]
    path = folder / f"robots-{robots}.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path


def _show(name: str, flights: list[Flight], target: float) -> None:
    best = max(flights, key=lambda f: f.report["sim_s"] / f.wall)
    factors = sorted(f.report["sim_s"] / f.wall for f in flights)
    ticks = best.report["sim_s"] / TICK
    print(
        f"{name}: {best.report['sim_s']:.0f} sim s in {best.wall:.2f} wall s, exit {best.code}, "
        f"stopped by {best.report['stopped_by']}"
    )
    spread = (
        f" (of {len(flights)}: {factors[0]:.0f}-{factors[-1]:.0f}x)" if len(flights) > 1 else ""
    )
    print(
        f"  real-time factor, process start included: {factors[-1]:6.0f} x{spread}"
        f"  (target >= {target:g}x)"
    )
    print(
        f"  first tick {statistics.median(f.first_tick for f in flights):.2f} s after the start; "
        f"exit {statistics.median(f.exit for f in flights):.2f} s after the sim's end (medians)"
    )
    per_second = {kind: n / best.report["sim_s"] for kind, n in best.deliveries.items()}
    print(
        f"  deliveries per simulated second: {sum(per_second.values()):.1f} "
        f"({', '.join(f'{kind} {n:.1f}' for kind, n in sorted(per_second.items()))})"
    )
    print(
        "  per process: CPU per tick (the run's own: the run process and its picture"
        " together, start and end included); peak memory (VmHWM)"
    )
    cpu = {"run": best.run_cpu} | {n: used["cpu_s"] for n, used in best.report["nodes"].items()}
    for name in dict.fromkeys([*cpu, *best.peaks]):
        per_tick = f"{cpu[name] / ticks * 1e6:7.1f} us" if name in cpu else " " * 10
        print(f"    {name:16s} {per_tick}  {_memory(best.peaks.get(name))}")


def _memory(peak: float | None) -> str:
    """A peak memory as the bench prints it, flagged when it is over MEMORY."""
    if peak is None:
        return "   not seen"
    return f"{peak:6.1f} MB" + ("" if peak <= MEMORY else f"  OVER {MEMORY:g} MB")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs of each (the best is shown)")
    repeat = parser.parse_args().repeat
    compileall.compile_dir(Path(ronde.__file__).parent, quiet=1)
    demo = [_fly(["run"], "report.json") for _ in range(repeat)]
    sim_alone = bench_core(sonars=True)
    _show("ronde run on the demo", demo, TARGETS[1])
    best = max(f.report["sim_s"] / f.wall for f in demo)
    print(
        f"  sim alone, same machine, same bench run: {sim_alone:6.0f} x; the run reaches "
        f"{best / sim_alone:.2f} of it (target >= 0.4)"
    )
    with tempfile.TemporaryDirectory() as folder:
        for robots in (3, 10):
            scenario = _scenario(robots, Path(folder))
            runs = [
                _fly(["scenario", str(scenario)], "seed-0/report.json")
                for _ in range(repeat if robots < 10 else 1)
            ]
            _show(f"{robots} robots by scenario", runs, TARGETS[robots])


if __name__ == "__main__":
    main()
