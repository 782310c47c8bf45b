"""Lockstep: the same seed and script give the same run, bit for bit, through real processes."""

from __future__ import annotations

import json

import pytest

from helpers import ARENA, run_ronde

pytestmark = pytest.mark.processes

SCRIPT = "m 2, 0.4, 0.4 & t 45, 30, 30; t -90; m 1"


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
