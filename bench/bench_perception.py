"""Perception with the composite model: localization from walls alone on two buildings
without beacons, beside odometry alone on the same seeds; NEES over a patrol; and CPU per
sonar report, beside the beacon-and-tracks perception core (ronde.perception.core) in the
same run.

Run: .venv/bin/python bench/bench_perception.py [--seeds N] [--minutes M]
(defaults 10 seeds of 10 minutes; the figures of issue 8 are --seeds 50). The rounds are the
closed-loop tests' (tests/test_perception_closed_loop.py): the demo floor with its beacons
taken away, and the museum floor of tests/data/places.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from statistics import NormalDist

import numpy as np

from ronde import wire
from ronde.closed_loop import ClosedLoop, rms
from ronde.perception.core import PerceptionCore
from ronde.perception.corrections import Correction
from ronde.perception.perceiver import Perceiver, Percepts
from ronde.places.model import PlaceNetwork
from ronde.sim.core import SimConfig

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))
from test_perception_closed_loop import ROUNDS, patrol  # noqa: E402  (the tests' rounds)

NO_BEACONS = SimConfig(beacons_on=False)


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
        self._pending = [0.0, 0.0]  # CPU since the last report: ours, the peer's

    def on_pose(self, pose: wire.Pose) -> None:
        self._pending[0] += _timed(super().on_pose, pose)[1]
        self._pending[1] += _timed(self.peer.on_pose, pose)[1]

    def on_beacons(self, batch: wire.BeaconBatch) -> list[Correction]:
        found, cpu = _timed(super().on_beacons, batch)
        self._pending[0] += cpu
        self._pending[1] += _timed(self.peer.on_beacons, batch)[1]
        return found

    def on_sonar(self, batch: wire.SonarBatch) -> Percepts:
        percepts, cpu = _timed(super().on_sonar, batch)
        self.ours.append(self._pending[0] + cpu)
        self.theirs.append(self._pending[1] + _timed(self.peer.on_sonar, batch)[1])
        self._pending = [0.0, 0.0]
        return percepts


def _timed(call, arg):
    start = time.process_time()
    result = call(arg)
    return result, time.process_time() - start


def cpu_per_report(seconds: float) -> None:
    """CPU per sonar report of the model-based perception and of the beacon-and-tracks core
    (its peer, which corrects from beacons alone), fed the same estimates and reports of one
    run of the demo round with its beacons."""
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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--minutes", type=float, default=10.0)
    args = parser.parse_args()
    seconds = 60.0 * args.minutes
    print(f"perception, first {args.seeds} seeds of a {args.minutes:g}-minute round, no beacons")
    start = time.perf_counter()
    demo = localization("demo", args.seeds, seconds)
    localization("museum", args.seeds, seconds)
    nees(demo, seconds)
    cpu_per_report(min(seconds, 300.0))
    print(f"  ({time.perf_counter() - start:.0f} s)")


if __name__ == "__main__":
    main()
