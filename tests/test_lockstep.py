"""Lockstep: the same seed and script give the same run, bit for bit, through real processes."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import pytest

from ronde.demo import DEMO_BUILDING, DEMO_WORLD
from ronde.recording import read_recording

from helpers import ARENA, run_ronde

pytestmark = pytest.mark.processes

SCRIPT = "m 2, 0.4, 0.4 & t 45, 30, 30; t -90; m 1"
MISSION = "be at vision-door during 00:00:50-00:01:00\n"


def _drive(seed: int) -> dict[str, dict[str, float]]:
    done = run_ronde(
        "drive",
        "--places",
        str(ARENA),
        "--start",
        "centre",
        "--seed",
        str(seed),
        "--script",
        SCRIPT,
        "--json",
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_same_seed_same_truth_and_estimate() -> None:
    first, second = _drive(5), _drive(5)
    assert first == second
    assert first["truth"]["t"] > 10.0


def test_another_seed_another_truth() -> None:
    assert _drive(5)["truth"] != _drive(6)["truth"]


def _fly(mission: Path, out: Path) -> list[tuple[str, bytes, int]]:
    """Every message the run recorded: key, payload, sim time (ns)."""
    done = run_ronde(
        "run",
        mission,
        *("--places", DEMO_BUILDING, "--start", "dock", "--world", DEMO_WORLD),
        *("--out", out, "--listen", "tcp/127.0.0.1:0"),
        timeout=300,
    )
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    return list(read_recording(out / "run.mcap"))


def test_the_same_run_records_the_same_traffic_bit_for_bit(tmp_path: Path) -> None:
    """The sim, perception and supervisor as processes, members running ahead of one
    another by their lags: what the sim records (every message, its payload and its sim
    time, in order) does not depend on how fast they ran. Only the recording's wall-clock
    start differs."""
    mission = tmp_path / "short.mission"
    mission.write_text(MISSION)
    first = _fly(mission, tmp_path / "first")
    assert _fly(mission, tmp_path / "second") == first
    keys = Counter(key for key, _, _ in first)
    for key in ("sim/batch/perception", "sim/ack/perception", "sim/ack/supervisor"):
        assert keys[f"ronde/r1/{key}"] > 100, key
    assert keys["ronde/r1/perception/model"] > 30  # one a ring turn (1.44 s)
    assert keys["ronde/r1/supervisor/events"] > 3 and keys["ronde/r1/supervisor/plan"] == 1
