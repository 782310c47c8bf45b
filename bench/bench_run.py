"""Real-time factor of the whole `ronde run` on the demo, beside the sim alone; peak memory
of every process of the run.

Run: .venv/bin/python bench/bench_run.py
The factor is simulated seconds over wall seconds from the command's start to its exit,
process start-up included. Targets: >= 200x (below 100x is a defect); <= 150 MB a process.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench_sim import bench_core

MEMORY_TARGET_MB = 150.0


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


def main() -> None:
    with tempfile.TemporaryDirectory() as out:
        command = [sys.executable, "-m", "ronde", "run", "--out", out]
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
    sim_alone = bench_core(sonars=True)
    factor = report["sim_s"] / wall
    print(
        f"ronde run on the demo: {report['sim_s']:.0f} sim s in {wall:.1f} wall s, exit "
        f"{process.returncode}, stopped by {report['stopped_by']}"
    )
    print(f"  real-time factor of the whole run: {factor:6.0f} x (target >= 200x, < 100x a defect)")
    print(
        f"  sim alone, same machine, same run: {sim_alone:6.0f} x "
        f"(the run reaches {factor / sim_alone:.2f} of it)"
    )
    print(f"peak memory per process (VmHWM, target <= {MEMORY_TARGET_MB:g} MB)")
    for name, mb in sorted(peaks.items()):
        print(f"  {name:20s} {mb:6.1f} MB{'' if mb <= MEMORY_TARGET_MB else '  OVER'}")


if __name__ == "__main__":
    main()
