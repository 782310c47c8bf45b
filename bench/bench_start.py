"""Start-up and exit of whole runs, measured from outside: the time from `ronde run`'s start
to the sim's first tick (and the CPU seconds the command's own process spent by then,
which the machine's load does not stretch), from the sim's end (the mission's) to the
command's exit, and the peak memory (VmHWM) of every process, for the demo and for ten
robots each flying the night round in its own copy of the demo building (bench_run's
scenario).

Run: .venv/bin/python bench/bench_start.py [--repeat N]
Medians of N runs of the demo (the ten robots flown once). ronde's modules are compiled to
bytecode first, as an installed package has them. Targets: first tick within 0.5 s; exit
within 0.3 s; <= 150 MB a process.
"""

from __future__ import annotations

import argparse
import compileall
import os
import statistics
import tempfile
from pathlib import Path

from bench_run import MEMORY, Flight, _fly, _memory, _scenario

import ronde

FIRST_TICK = 0.5  # s from the command's start
EXIT = 0.3  # s from the sim's end


def _show(name: str, flights: list[Flight]) -> None:
    first = statistics.median(f.first_tick for f in flights)
    exit_ = statistics.median(f.exit for f in flights)
    spread = ""
    if len(flights) > 1:
        firsts = sorted(f.first_tick for f in flights)
        exits = sorted(f.exit for f in flights)
        spread = (
            f" (of {len(flights)}: first tick {firsts[0]:.2f}-{firsts[-1]:.2f} s,"
            f" exit {exits[0]:.2f}-{exits[-1]:.2f} s)"
        )
    print(f"{name}: exit code {flights[0].code}, stopped by {flights[0].report['stopped_by']}")
    print(f"  first tick {first:.2f} s after the start (target <= {FIRST_TICK:g} s)")
    cpu = statistics.median(f.cpu_to_first_tick for f in flights)
    print(f"  CPU of the command's process by then: {cpu:.2f} s (the load makes the rest)")
    print(f"  exit {exit_:.2f} s after the sim's end (target <= {EXIT:g} s){spread}")
    peaks: dict[str, list[float]] = {}
    for flight in flights:
        for process, mb in flight.peaks.items():
            peaks.setdefault(process, []).append(mb)
    over = sum(1 for mbs in peaks.values() if max(mbs) > MEMORY)
    print(f"  peak memory (VmHWM, the largest of the runs): {over} process(es) over {MEMORY:g} MB")
    for process, mbs in peaks.items():
        print(f"    {process:16s} {_memory(max(mbs))}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs of the demo (medians shown)")
    repeat = parser.parse_args().repeat
    compileall.compile_dir(Path(ronde.__file__).parent, quiet=1)
    print(f"load average before: {' '.join(f'{load:.2f}' for load in os.getloadavg())}")
    demo = ["run", "--listen", "tcp/127.0.0.1:0"]  # any free port: another run may hold 7447
    _show("ronde run on the demo", [_fly(demo, "report.json") for _ in range(repeat)])
    with tempfile.TemporaryDirectory() as folder:
        scenario = _scenario(10, Path(folder))
        _show("10 robots by scenario", [_fly(["scenario", str(scenario)], "seed-0/report.json")])
    print(f"load average after: {' '.join(f'{load:.2f}' for load in os.getloadavg())}")


if __name__ == "__main__":
    main()
