"""Perception with the composite model: localization from walls alone on two buildings
without beacons, beside odometry alone on the same seeds; NEES over a patrol; and CPU per
sonar report, beside the beacon-and-tracks perception core (ronde.perception.core) in the
same run.

Then the same figures of `ronde run`'s demo night round, as processes, on the demo and on
a copy without beacons: walls on and off, the robot uncalibrated (as a user first runs it)
and calibrated (as `ronde calibrate` measures each seed's robot).

Run: .venv/bin/python bench/bench_perception.py [--seeds N] [--minutes M] [--runs R]
[--cpu-only] [--reference DIR]
(defaults 10 seeds of 10 minutes and 3 runs; the figures of issue 8 are --seeds 50). The
rounds are the closed-loop tests' (tests/test_perception_closed_loop.py): the demo floor
with its beacons taken away, and the museum floor of tests/data/places. `--cpu-only` prints
the CPU per sonar report alone; `--reference DIR` (another revision's tree, say
`git worktree add /tmp/main main`) also times that revision's perception on the very inputs
this one was fed, replayed in turn with this one's (REPLAYS times each, the best median
kept), and prints the ratio.
"""

from __future__ import annotations

import argparse
import math
import os
import pickle
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from statistics import NormalDist

import numpy as np

from ronde import wire
from ronde.closed_loop import ClosedLoop, rms
from ronde.demo import DEMO_BUILDING, DEMO_MISSION
from ronde.flight import calibration_file, fly
from ronde.missions.taskfile import parse_mission
from ronde.perception.core import PerceptionCore
from ronde.perception.corrections import Correction
from ronde.perception.perceiver import Perceiver, Percepts
from ronde.places.load import load_network
from ronde.places.model import PlaceNetwork
from ronde.run import RobotRun, RunSpec
from ronde.sim.core import SimConfig

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
from test_perception_closed_loop import ROUNDS, patrol  # noqa: E402  (the tests' rounds)

NO_BEACONS = SimConfig(beacons_on=False)
REPLAYS = 5  # replays of the inputs by this tree and by the reference tree, in turn


def chi2_quantile(p: float, dof: int) -> float:
    """Wilson-Hilferty: within 0.1 % of the chi-square quantile for dof >= 30."""
    z = NormalDist().inv_cdf(p)
    return dof * (1 - 2 / (9 * dof) + z * math.sqrt(2 / (9 * dof))) ** 3


def localization(building: str, seeds: int, seconds: float) -> list[ClosedLoop]:
    """rms and max of position and heading error over all seeds, walls and odometry alone."""
    kept = []
    for walls in (True, False):
        position, heading, worst, contacts = [], [], [], 0
        for seed in range(seeds):
            loop = patrol(building, seed, seconds, walls=walls)
            e = loop.record.errors()
            position.append(np.hypot(e[:, 0], e[:, 1]))
            heading.append(np.degrees(e[:, 2]))
            worst.append(float(position[-1].max()))
            contacts += len(loop.record.contacts)
            if walls:
                kept.append(loop)
        p, h = np.concatenate(position), np.concatenate(heading)
        label = "walls alone   " if walls else "odometry alone"
        print(
            f"  {building:6s} {label}: position rms {rms(p) * 100:5.1f} cm, max "
            f"{p.max() * 100:6.1f} cm (worst seed {int(np.argmax(worst))}); heading rms "
            f"{rms(h):4.2f} deg, max {np.abs(h).max():5.2f} deg; contacts {contacts}"
        )
    return kept


def nees(loops: list[ClosedLoop], seconds: float) -> None:
    """ANEES over the seeds every minute from 20 s, against Bonferroni-corrected chi-square
    bounds (a consistent filter passes all with probability >= 95 %), and the run mean."""
    instants = np.arange(20.0, seconds + 1e-9, 60.0)
    values = []
    for loop in loops:
        t = np.array(loop.record.t)
        e = loop.record.errors()
        picked = [int(np.argmin(np.abs(t - s))) for s in instants]
        values.append([float(e[i] @ np.linalg.solve(loop.record.cov[i], e[i])) for i in picked])
    n = len(loops)
    anees = np.mean(values, axis=0)
    alpha = 0.05 / (2 * len(instants))
    low, high = chi2_quantile(alpha, 3 * n) / n, chi2_quantile(1 - alpha, 3 * n) / n
    inside = int(np.sum((anees >= low) & (anees <= high)))
    whole = float(np.mean([loop.record.nees(10.0).mean() for loop in loops]))
    print(f"  ANEES over {n} seeds at {instants.astype(int).tolist()} s:")
    print(f"    {np.round(anees, 2).tolist()}")
    print(f"  Bonferroni bounds [{low:.2f}, {high:.2f}]: {inside} of {len(instants)} inside")
    print(f"  mean NEES over the runs {whole:.2f} (3 expected)")
    for kind in ("wall", "wall-range"):
        nis = np.array(
            [
                c.nis
                for loop in loops
                for c in loop.record.corrections
                if c.kind == kind and c.accepted
            ]
        )
        expected = 2 if kind == "wall" else 1
        print(f"  NIS of {kind}: mean {nis.mean():.3f} over {len(nis)} (expected {expected})")


class Timed(Perceiver):
    """Model-based perception that times itself per sonar report (the estimates since the
    last report counted in), and gives the peer core the same inputs, timed alike."""

    def __init__(self, network: PlaceNetwork) -> None:
        super().__init__(network)
        self.peer = PerceptionCore(network)
        self.ours: list[float] = []
        self.theirs: list[float] = []
        self.inputs: list[tuple[str, object]] = []  # what it was fed, in order, to replay
        self._pending = [0.0, 0.0]  # CPU since the last report: ours, the peer's

    def on_pose(self, pose: wire.Pose) -> None:
        self.inputs.append(("on_pose", pose))
        self._pending[0] += _timed(super().on_pose, pose)[1]
        self._pending[1] += _timed(self.peer.on_pose, pose)[1]

    def on_beacons(self, batch: wire.BeaconBatch) -> list[Correction]:
        self.inputs.append(("on_beacons", batch))
        found, cpu = _timed(super().on_beacons, batch)
        self._pending[0] += cpu
        self._pending[1] += _timed(self.peer.on_beacons, batch)[1]
        return found

    def on_sonar(self, batch: wire.SonarBatch) -> Percepts:
        self.inputs.append(("on_sonar", batch))
        percepts, cpu = _timed(super().on_sonar, batch)
        self.ours.append(self._pending[0] + cpu)
        self.theirs.append(self._pending[1] + _timed(self.peer.on_sonar, batch)[1])
        self._pending = [0.0, 0.0]
        return percepts

    def on_correction(self, reply: wire.Reply) -> None:
        self.inputs.append(("on_correction", reply))
        super().on_correction(reply)
        self.peer.on_correction(reply)


def replayed(network: PlaceNetwork, inputs: list[tuple[str, object]]) -> list[float]:
    """CPU per sonar report (ms) of a fresh Perceiver fed `inputs` again (the estimates since
    the last report counted in)."""
    perceiver, cpu, pending = Perceiver(network), [], 0.0
    for method, arg in inputs:
        pending += _timed(getattr(perceiver, method), arg)[1]
        if method == "on_sonar":
            cpu.append(pending * 1e3)
            pending = 0.0
    return cpu


def _fed(path: Path) -> tuple[PlaceNetwork, list[tuple[str, object]]]:
    return pickle.loads(path.read_bytes())


def _timed(call, arg):
    start = time.process_time()
    result = call(arg)
    return result, time.process_time() - start


def cpu_per_report(seconds: float, reference: Path | None = None) -> None:
    """CPU per sonar report of the model-based perception and of the beacon-and-tracks core
    (its peer, which corrects from beacons alone), fed the same estimates and reports of one
    run of the demo round with its beacons; then, given a `reference` tree, the model
    perception of this tree and of that one replayed on those inputs."""
    network, start, names = ROUNDS["demo"]
    loop = ClosedLoop(network, start, seed=0)
    loop.perceiver = timed = Timed(network)
    loop.drive([(network.places[n].x, network.places[n].y) for n in names])
    loop.run(seconds)
    ours, theirs = np.array(timed.ours) * 1e3, np.array(timed.theirs) * 1e3
    print(
        f"  CPU per sonar report over {len(ours)} reports: model perception median "
        f"{np.median(ours):.2f} ms, p99 {np.quantile(ours, 0.99):.2f} ms; beacons and tracks "
        f"median {np.median(theirs):.2f} ms, p99 {np.quantile(theirs, 0.99):.2f} ms; ratio of "
        f"medians {np.median(ours) / np.median(theirs):.1f}"
    )
    if reference is None:
        return
    best: dict[str, np.ndarray] = {}
    with tempfile.TemporaryDirectory() as folder:
        fed = Path(folder) / "inputs.pickle"
        fed.write_bytes(pickle.dumps((network, timed.inputs)))
        env = {**os.environ, "PYTHONPATH": str(reference)}
        command = [sys.executable, __file__, "--replay", str(fed)]
        for _ in range(REPLAYS):  # alternated, so that both see the same load
            out = subprocess.run(command, env=env, capture_output=True, text=True, check=True)
            for tree, cpu in (("reference", out.stdout.split()), ("this", replayed(*_fed(fed)))):
                ms = np.array(cpu, dtype=float)
                if tree not in best or np.median(ms) < np.median(best[tree]):
                    best[tree] = ms
    for tree, name in (("this", "this tree"), ("reference", str(reference))):
        ms = best[tree]
        print(
            f"  the same inputs replayed ({REPLAYS} times each, alternated; the best): {name} "
            f"median {np.median(ms):.3f} ms, mean {ms.mean():.3f} ms per sonar report"
        )
    ratio = np.median(best["this"]) / np.median(best["reference"])
    print(f"  ratio of medians, this tree to {reference}: {ratio:.2f}")


def real_runs(seeds: int) -> None:
    """`ronde run`'s demo night round (its nodes as processes) on the demo and on a copy
    without its beacons, perception correcting from the walls or not, the robot calibrated
    or not: localization rms and max from report.json."""
    text = DEMO_BUILDING.read_text()
    beaconless = text[: text.index("\nbeacons:")] + "\n"
    with tempfile.TemporaryDirectory() as folder:
        copy = Path(folder) / "lab-no-beacons.yaml"
        copy.write_text(beaconless)
        for name, places in (("demo", DEMO_BUILDING), ("demo without beacons", copy)):
            network = load_network(places)
            mission = parse_mission(DEMO_MISSION.read_text(), str(DEMO_MISSION), network)
            for walls, calibrated in ((True, False), (True, True), (False, True)):
                found = []
                for seed in range(seeds):
                    out = Path(folder) / f"{name}-{walls}-{calibrated}-{seed}"
                    file = calibration_file(Path(folder), seed) if calibrated else None
                    robot = RobotRun("r1", "dock", mission, DEMO_MISSION, file)
                    spec = RunSpec(places, network, (robot,), out, seed=seed, walls=walls)
                    flown = fly(spec)
                    where = flown.report["robots"]["r1"]["localization"]
                    found.append((where["rms_m"], where["max_m"], flown.success))
                rms_cm = 100 * math.sqrt(np.mean([f[0] ** 2 for f in found]))
                worst = 100 * max(f[1] for f in found)
                done = sum(f[2] for f in found)
                how = f"walls {'on ' if walls else 'off'}, {'' if calibrated else 'un'}calibrated"
                print(
                    f"  ronde run, {name:20s} {how:23s}: position rms "
                    f"{rms_cm:5.1f} cm, max {worst:5.1f} cm over seeds 0-{seeds - 1}; "
                    f"{done} of {seeds} rounds succeeded"
                )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--runs", type=int, default=3, help="seeds of `ronde run` (0: none)")
    parser.add_argument("--cpu-only", action="store_true", help="the CPU per sonar report alone")
    parser.add_argument("--reference", type=Path, help="another revision's tree, timed beside")
    parser.add_argument("--replay", type=Path, help=argparse.SUPPRESS)  # the reference's side
    args = parser.parse_args()
    if args.replay is not None:
        print(" ".join(f"{ms!r}" for ms in replayed(*_fed(args.replay))))
        return
    seconds = 60.0 * args.minutes
    if args.cpu_only:
        print("perception, CPU per sonar report on the demo round with its beacons")
        cpu_per_report(min(seconds, 300.0), args.reference)
        return
    print(f"perception, first {args.seeds} seeds of a {args.minutes:g}-minute round, no beacons")
    start = time.perf_counter()
    demo = localization("demo", args.seeds, seconds)
    localization("museum", args.seeds, seconds)
    nees(demo, seconds)
    cpu_per_report(min(seconds, 300.0), args.reference)
    if args.runs:
        real_runs(args.runs)
    print(f"  ({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
