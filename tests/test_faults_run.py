"""Faults carried out by `ronde run` on its real processes: a node killed or stalled,
replaced, the vehicle on odometry meanwhile, and the same run every time."""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest

from ronde import wire
from ronde.recording import read_recording

from helpers import SCENARIOS, run_ronde

pytestmark = pytest.mark.processes


def fly(scenario: str, out: Path) -> Path:
    """Run a bundled scenario's seed 0 into `out`; its run's folder."""
    done = run_ronde("scenario", str(SCENARIOS / scenario), "--out", str(out), timeout=600)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    return out / "seed-0"


def recorded(run: Path, topic: str, kind: type[wire.Message]) -> list:
    return [
        wire.decode(payload, kind)
        for key, payload, _ in read_recording(run / "run.mcap")
        if key == f"ronde/r1/{topic}"
    ]


@pytest.mark.timeout(900)
def test_a_killed_perception_is_replaced_and_the_vehicle_drives_on_odometry_meanwhile(
    tmp_path: Path,
) -> None:
    run = fly("perception-killed.scenario.yaml", tmp_path / "a")
    report = json.loads((run / "report.json").read_text())
    (restart,) = report["robots"]["r1"]["restarts"]
    assert restart == {
        "t": pytest.approx(20.08),
        "node": "perception",
        "cause": "killed",
        "joins": pytest.approx(23.08),
    }
    assert report["exits"] == {"sim": 0, "r1-perception": 0, "r1-supervisor": 0}
    logs = run / "logs"
    assert "left" not in (logs / "r1-perception.log").read_text()  # killed, no goodbye
    assert "joined the sim's lockstep" in (logs / "r1-perception.restart-1.log").read_text()
    poses = recorded(run, "vehicle/pose", wire.Pose)
    spread = {round(p.t, 2): float(np.trace(np.array(p.cov)[:2, :2])) for p in poses}
    # the corrections of its last batch (19.92 s) land 6 ticks later, by 20.40 s
    alone = [spread[t] for t in sorted(spread) if 20.44 <= t <= 23.1]
    assert all(b > a for a, b in itertools.pairwise(alone))  # odometry alone: it grows
    later = [spread[t] for t in sorted(spread) if 26.0 <= t <= 30.0]
    assert max(later) < alone[-1]  # corrected from the walls again
    percepts = recorded(run, "perception/events", wire.PerceptionEvent)
    assert not [p for p in percepts if p.kind == "kidnap"]  # a replacement is not lost
    again = fly("perception-killed.scenario.yaml", tmp_path / "b")
    first, second = recorded(run, "sim/truth", wire.Truth), recorded(again, "sim/truth", wire.Truth)
    assert [m for m in first if m.t < 150] == [m for m in second if m.t < 150]


@pytest.mark.timeout(900)
def test_a_short_stall_is_continued_and_a_long_one_lost_and_replaced_the_same_each_run(
    tmp_path: Path,
) -> None:
    run = fly("perception-stalled.scenario.yaml", tmp_path / "a")
    events = recorded(run, "sim/events", wire.SimEvent)
    told = [(round(e.t, 2), e.kind, e.detail.get("fault"), e.detail.get("state")) for e in events]
    assert told == [
        (10.0, "fault", "stall", None),
        (10.56, "fault", "stall", "end"),
        (25.0, "fault", "stall", None),
        (26.0, "node-lost", None, None),
        (26.0, "restart", None, None),
    ]
    logs = run / "logs"
    assert (logs / "r1-perception.log").read_text().count("joined") == 1  # continued, not rejoined
    report = json.loads((run / "report.json").read_text())
    assert [r["cause"] for r in report["robots"]["r1"]["restarts"]] == ["stalled"]
    again = fly("perception-stalled.scenario.yaml", tmp_path / "b")
    for topic, kind in (("sim/truth", wire.Truth), ("vehicle/pose", wire.Pose)):
        first, second = recorded(run, topic, kind), recorded(again, topic, kind)
        assert [m for m in first if m.t < 150] == [m for m in second if m.t < 150], topic


@pytest.mark.timeout(600)
def test_without_its_supervisor_the_vehicle_stops_after_a_second_and_says_so(
    tmp_path: Path,
) -> None:
    run = fly("supervisor-killed.scenario.yaml", tmp_path)
    said = [(round(e.t, 2), e.kind) for e in recorded(run, "vehicle/events", wire.VehicleEvent)]
    assert said[0] == (21.12, "stopped")  # heard last at 20.08
    assert said[1][1] == "supervisor-heard" and 23.08 <= said[1][0] <= 23.5
    truths = recorded(run, "sim/truth", wire.Truth)
    # it brakes from 0.5 m/s at the move's 0.3 m/s^2 and stands until the replacement drives
    assert all(abs(t.v_s) < 1e-3 for t in truths if 22.8 <= t.t <= 23.1)
    assert max(t.v_s for t in truths if 21.1 <= t.t <= 21.2) > 0.3


@pytest.mark.timeout(600)
def test_a_kidnap_is_reported_by_perception_within_three_ring_turns(tmp_path: Path) -> None:
    run = fly("kidnap.scenario.yaml", tmp_path)
    percepts = recorded(run, "perception/events", wire.PerceptionEvent)
    (kidnap,) = [p for p in percepts if p.kind == "kidnap"]
    assert 60.0 + 2 * 1.44 < kidnap.t <= 60.0 + 4 * 1.44  # the third turn out of gate
    assert (kidnap.x, kidnap.y) == pytest.approx((18.75, 12.0), abs=0.1)  # where it believes
    (relocalized,) = [p for p in percepts if p.kind == "relocalized"]
    assert relocalized.t == kidnap.t and not [p for p in percepts if p.kind == "lost"]
    truth = [t for t in recorded(run, "sim/truth", wire.Truth) if t.t <= relocalized.t][-1]
    x, y, theta = relocalized.detail["to"]
    assert (x, y) == pytest.approx((truth.x, truth.y), abs=0.1)  # 1 m east of the estimate
    assert abs(math.remainder(theta - truth.theta, 2 * math.pi)) < math.radians(3.0)
    assert relocalized.detail["from"][:2] == pytest.approx([kidnap.x, kidnap.y])
    poses = [p for p in recorded(run, "vehicle/pose", wire.Pose) if p.t > relocalized.t + 1.0]
    truths = {round(t.t, 3): t for t in recorded(run, "sim/truth", wire.Truth)}
    errors = [
        math.hypot(p.x - truths[round(p.t, 3)].x, p.y - truths[round(p.t, 3)].y)
        for p in poses
        if round(p.t, 3) in truths
    ]
    assert errors and max(errors) < 0.1  # reset, then corrected from there on
