"""`ronde scenario FILE` on the bundled scenarios, flown by real processes. The scenarios'
verdicts are tests of their own: ronde's pytest plugin collects tests/scenarios/*.scenario.yaml,
one test per task and seed."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from mcap.reader import make_reader

from helpers import SCENARIOS, run_ronde

pytestmark = pytest.mark.processes


@pytest.mark.timeout(900)
def test_a_run_leaves_its_report_picture_and_readable_mcap(tmp_path: Path) -> None:
    scenario = SCENARIOS / "be-at.scenario.yaml"
    done = run_ronde("scenario", str(scenario), "--out", str(tmp_path), timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    run = tmp_path / "seed-0"
    report = json.loads((run / "report.json").read_text())
    assert report["success"] is True
    assert report["robots"]["r1"]["tasks"][0]["success"] is True
    assert report["robots"]["r1"]["localization"]["rms_m"] < 0.2
    assert (run / "run.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    topics = {}
    plans = []
    with (run / "run.mcap").open("rb") as stream:
        for _, channel, message in make_reader(stream).iter_messages():
            topics[channel.topic] = topics.get(channel.topic, 0) + 1
            if not channel.topic.startswith("ronde/"):  # Foxglove's channels, beside ronde's
                assert channel.message_encoding == "protobuf", channel.topic
                continue
            assert channel.message_encoding == "json"
            json.loads(message.data)
            if channel.topic == "ronde/r1/supervisor/plan":
                plans.append(json.loads(message.data))
    for key in ("sim/truth", "sim/clock", "vehicle/pose", "supervisor/events"):
        assert topics.get(f"ronde/r1/{key}", 0) > 0, key
    # the supervisor announced its plan once, and the report gives that plan
    assert len(plans) == 1
    planned = report["robots"]["r1"]["planned"]
    assert (planned["distance_m"], planned["duration_s"]) == (
        plans[0]["distance"],
        plans[0]["duration"],
    )
    assert planned["subgoals"] == plans[0]["subgoals"]
    assert [s["kind"] for s in planned["subgoals"]] == ["route", "wait", "hold"]


def test_a_mission_the_planner_refuses_against_expectation_is_a_mismatch_on_stdout(
    tmp_path: Path,
) -> None:
    scenario = tmp_path / "late.scenario.yaml"
    scenario.write_text(
        "name: late\nrobots:\n  - name: r1\n    start: corridor-1\n"
        "    mission: be at office-4 during 00:00:20-00:00:50\n"
    )
    done = run_ronde("scenario", scenario, "--out", tmp_path / "out")
    assert done.returncode == 1, done.stdout + done.stderr
    lines = " ".join(done.stdout.split())
    assert (
        "mismatch: seed 0: r1 t1 expected success, got infeasible"
        " (t1: office-4 cannot be reached before 00:00:20" in lines
    )
    assert "infeasible" not in done.stderr
    assert not (tmp_path / "out" / "seed-0" / "logs").exists()  # nothing flew
