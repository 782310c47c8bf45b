"""Real-time factor of the whole `ronde run` on the demo, beside the sim alone; peak memory
of every process of the run.

Run: .venv/bin/python bench/bench_run.py
The factor is simulated seconds over wall seconds from the command's start to its exit,
process start-up included. Targets: >= 200x (below 100x is a defect); <= 150 MB a process.
A one-second mission, timed the same way, gives the fixed cost of a run (starting the
processes, their imports, reading the recording back, the picture); the rest is per tick.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench_sim import bench_core

from ronde.demo import DEMO_BUILDING
from ronde.sim.core import DEFAULT_CONFIG

MEMORY_TARGET_MB = 150.0
TICK = DEFAULT_CONFIG.tick


def _children(pid: int) -> list[int]:
    found, todo = [], [pid]
    while todo:
        parent = todo.pop()
        try:
            kids = Path(f"/proc/{parent}/task/{parent}/children").read_text().split()
        except OSError:
            continue
        found += [int(k) for k in kids]
        todo += [int(k) for k in kids]
    return found


def _sample(pid: int) -> tuple[str, float] | None:
    """The process's name (its ronde command) and its peak resident memory in MB."""
    try:
        argv = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
        status = Path(f"/proc/{pid}/status").read_text().splitlines()
    except OSError:
        return None
    words = [a.decode() for a in argv if a]
    if not words:  # a process that is exiting
        return None
    name = " ".join(words[words.index("ronde") + 1 :][:1]) if "ronde" in words else words[-1]
    robot = words[words.index("--robot") + 1] if "--robot" in words else ""
    peak = next((int(line.split()[1]) / 1024 for line in status if line.startswith("VmHWM")), 0.0)
    return f"{robot} {name}".strip(), peak


def _fly(*args: str) -> tuple[float, int, dict, dict[str, float]]:
    """`ronde run ARGS`: wall seconds from start to exit, exit code, its report, and the
    peak memory of every process."""
    with tempfile.TemporaryDirectory() as out:
        command = [sys.executable, "-m", "ronde", "run", *args, "--out", out]
        start = time.monotonic()
        process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        peaks = {"run": 0.0}
        while process.poll() is None:
            for pid in [process.pid, *_children(process.pid)]:
                sample = _sample(pid)
                if sample is not None:
                    name = "run" if pid == process.pid else sample[0]
                    peaks[name] = max(peaks.get(name, 0.0), sample[1])
            time.sleep(0.2)
        wall = time.monotonic() - start
        report = json.loads((Path(out) / "report.json").read_text())
    return wall, process.returncode, report, peaks


def main() -> None:
    wall, code, report, peaks = _fly()
    with tempfile.TemporaryDirectory() as folder:
        second = Path(folder) / "second.mission"
        second.write_text("be at dock during 00:00:00-00:00:01\n")
        fixed, _, _, _ = _fly(str(second), "--places", str(DEMO_BUILDING), "--start", "dock")
    sim_alone = bench_core(sonars=True)
    factor = report["sim_s"] / wall
    print(
        f"ronde run on the demo: {report['sim_s']:.0f} sim s in {wall:.1f} wall s, exit "
        f"{code}, stopped by {report['stopped_by']}"
    )
    print(f"  real-time factor of the whole run: {factor:6.0f} x (target >= 200x, < 100x a defect)")
    print(
        f"  sim alone, same machine, same run: {sim_alone:6.0f} x "
        f"(the run reaches {factor / sim_alone:.2f} of it)"
    )
    ticks = report["sim_s"] / TICK
    print(
        f"  fixed cost (a 1 s mission, start to exit): {fixed:.1f} s, so at most "
        f"{report['sim_s'] / fixed:.0f} x for the demo; the rest is "
        f"{(wall - fixed) / ticks * 1e3:.2f} ms a tick over {ticks:.0f} ticks"
    )
    print(f"peak memory per process (VmHWM, target <= {MEMORY_TARGET_MB:g} MB)")
    for name, mb in sorted(peaks.items()):
        print(f"  {name:20s} {mb:6.1f} MB{'' if mb <= MEMORY_TARGET_MB else '  OVER'}")


if __name__ == "__main__":
    main()
