"""Ten robots, each on its own patrol of the demo building in its own world, for a 30-minute
mission in lockstep: the real-time factor, each process's peak memory, the deliveries per
simulated second, whether anything was dropped (the recording's messages on each key against
what each node says it sent and received, ronde.delivered), whether any message crossed
namespaces (ronde.crosstalk), and the verdicts against those the scenario expects.

Run: .venv/bin/python bench/bench_load.py [--robots N] [--minutes M] [--out DIR]
Each robot patrols offices and corridor waypoints in its own order: a be-at task every
PERIOD s, held for HOLD s, for as many as fit in the mission. The factor is simulated
seconds over wall seconds from the command's start to its exit. Exit 1 when a verdict
differs from the expected one, a message was dropped or one crossed namespaces.
Target: ten robots >= 25x (as bench_run's), <= 150 MB a process.
"""

from __future__ import annotations

import argparse
import compileall
import json
import os
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

from bench_run import STARTS, _deliveries

import ronde
from ronde import crosstalk, delivered
from ronde.recording import read_recording
from ronde.scenario import load_scenario

PATROL = ("office-1", "corridor-2", "office-3", "corridor-4", "office-4", "corridor-3")
PATROL += ("office-2", "corridor-1")
PERIOD = 120  # s between two be-at windows' starts
HOLD = 30  # s each window lasts; the first opens at PERIOD - HOLD
TARGET = 25.0  # x, ten robots
MAX_MB = 150.0


def _clock(seconds: int) -> str:
    return f"{seconds // 3600:02d}:{seconds // 60 % 60:02d}:{seconds % 60:02d}"


def patrol(index: int, minutes: float) -> list[str]:
    """Robot `index`'s tasks: the patrol's places from its own first one, every other
    robot going round the other way."""
    order = PATROL[index % len(PATROL) :] + PATROL[: index % len(PATROL)]
    if index % 2:
        order = order[:1] + order[1:][::-1]
    tasks, k = [], 0
    while (k + 1) * PERIOD <= minutes * 60:
        start = (k + 1) * PERIOD - HOLD
        place = order[k % len(order)]
        tasks.append(f"be at {place} during {_clock(start)}-{_clock(start + HOLD)}")
        k += 1
    return tasks


def write_scenario(robots: int, minutes: float, folder: Path) -> Path:
    """A scenario of `robots` robots on their patrols, every task expected to succeed."""
    lines = [f"name: {robots} robots on patrol for {minutes:g} minutes", "places: demo"]
    lines.append("robots:")
    for index in range(robots):
        tasks = patrol(index, minutes)
        expect = ", ".join(f"t{k + 1}: success" for k in range(len(tasks)))
        lines += [f"  - name: r{index + 1}", f"    start: {STARTS[index % len(STARTS)]}"]
        lines += ["    mission: |", *(f"      {task}" for task in tasks)]
        lines.append(f"    expect: {{{expect}}}")
    path = folder / f"patrol-{robots}.scenario.yaml"
    path.write_text("\n".join(lines) + "\n")
    return path


def _fly(scenario: Path, out: Path) -> tuple[float, int, float]:
    """`ronde scenario SCENARIO --out OUT`: its wall seconds, exit code and the peak memory
    of the run process itself (its nodes' are in the report)."""
    command = [sys.executable, "-m", "ronde", "scenario", str(scenario), "--out", str(out)]
    start = time.time()
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(process.pid, 0)
    wall = time.time() - start
    if process.stderr is not None:
        sys.stderr.write(process.stderr.read().decode())
    return wall, os.waitstatus_to_exitcode(status), usage.ru_maxrss / 1024


def _verdicts(report: dict, scenario_path: Path) -> list[str]:
    """What differs from the expected verdicts, robot by robot, and prints each robot's."""
    scenario = load_scenario(scenario_path)
    wrong = []
    for spec in scenario.robots:
        tasks = report["robots"][spec.name]["tasks"]
        got = {task["task"]: "success" if task["success"] else "failure" for task in tasks}
        differs = [t for t, v in spec.expect.items() if got.get(t) != v]
        print(f"    {spec.name}: {len(got) - len(differs)}/{len(spec.expect)} as expected")
        wrong += [f"{spec.name} {t}: {got.get(t)}, expected {spec.expect[t]}" for t in differs]
    return wrong


def _dropped(run: Path) -> list[str]:
    """Prints the comparison of every key; what does not add up."""
    sim, members = delivered.run_counts(run)
    recorded = Counter(key for key, _, _ in read_recording(run / "run.mcap"))
    rows = delivered.compare(sim, members, recorded)
    print(f"  {'key':38s} {'made by':16s} {'made':>7s} {'received':>8s} {'recorded':>8s}")
    for row in rows:
        received = "-" if row.received is None else str(row.received)
        note = f"  {row.problem}" if row.problem else (f"  {row.late} late" if row.late else "")
        print(
            f"  {row.key:38s} {row.made_by:16s} {row.made:7d} {received:>8s} "
            f"{row.recorded:8d}{note}"
        )
    problems = [f"{row.key}: {row.problem}" for row in rows if row.problem]
    messages = ((key, payload) for key, payload, _ in read_recording(run / "run.mcap"))
    missing = delivered.unanswered(messages)
    print(f"  batches (but the last) without their answer in the recording: {missing or 'none'}")
    return problems + [f"{key}: no answer to ticks {ticks}" for key, ticks in missing.items()]


def _crossed(run: Path, scenario_path: Path) -> list[str]:
    scenario = load_scenario(scenario_path)
    places = scenario.network.places
    starts = {r.name: (r.start, (places[r.start].x, places[r.start].y)) for r in scenario.robots}
    messages = ((key, payload) for key, payload, _ in read_recording(run / "run.mcap"))
    checked, problems = crosstalk.check(messages, starts)
    print(f"  cross-talk: {checked} messages checked, {len(problems)} out of their namespace")
    for problem in problems[:10]:
        print(f"    {problem}")
    return problems


def check(robots: int, minutes: float, folder: Path) -> int:
    """Fly the patrols, print the figures and checks; the exit code."""
    scenario = write_scenario(robots, minutes, folder)
    out = folder / "out"
    wall, code, run_mb = _fly(scenario, out)
    run = out / "seed-0"
    report = json.loads((run / "report.json").read_text())
    sim_s = report["sim_s"]
    print(f"{robots} robots on patrol, {minutes:g} min: {sim_s:.0f} sim s in {wall:.1f} wall s")
    print(f"  exit {code}, stopped by {report['stopped_by']}, load {os.getloadavg()[0]:.1f}")
    target = f"  (target >= {TARGET:g}x)" if robots == 10 else ""
    print(f"  real-time factor, process start included: {sim_s / wall:.1f} x{target}")
    per_second = {kind: n / sim_s for kind, n in _deliveries(run / "run.mcap").items()}
    print(
        f"  deliveries per simulated second: {sum(per_second.values()):.1f} "
        f"({', '.join(f'{kind} {n:.1f}' for kind, n in sorted(per_second.items()))})"
    )
    print("  peak memory per process (VmHWM; the run's ru_maxrss, its forked nodes' included):")
    rows = {"run": run_mb, **{n: used["peak_mb"] for n, used in report["nodes"].items()}}
    for node, mb in rows.items():
        print(f"    {node:16s} {mb:6.1f} MB{'  OVER' if mb > MAX_MB else ''}")
    print(f"    total {sum(rows.values()):.0f} MB over {len(rows)} processes")
    print("  verdicts:")
    failures = _verdicts(report, scenario)
    print("  what each node made, what the others received, what the recording holds:")
    failures += _dropped(run) + _crossed(run, scenario)
    if code != 0:
        failures.append(f"ronde scenario exited {code}")
    for failure in failures:
        print(f"FAIL {failure}")
    print("every verdict as expected, nothing dropped, no cross-talk" if not failures else "")
    return 1 if failures else 0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=10, help="robots on patrol")
    parser.add_argument("--minutes", type=float, default=30.0, help="the mission's length")
    parser.add_argument("--out", type=Path, help="keep the run here (default: a temporary)")
    args = parser.parse_args()
    compileall.compile_dir(Path(ronde.__file__).parent, quiet=1)
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        sys.exit(check(args.robots, args.minutes, args.out))
    with tempfile.TemporaryDirectory() as folder:
        sys.exit(check(args.robots, args.minutes, Path(folder)))


if __name__ == "__main__":
    main()
