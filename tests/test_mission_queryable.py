"""The supervisor's mission queryable through real processes: `ronde mission` asks for the
status and cancels a task; a bad request gets exit 2 and changes nothing."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

from ronde.demo import DEMO_BUILDING
from ronde.launch import Launch

from helpers import run_ronde

pytestmark = pytest.mark.processes

MISSION = "be at vision-door during 00:05:00-00:06:00\nbe at dock during 00:08:00-00:09:00\n"


def _mission(launch: Launch, *request: str, timeout: float = 5.0) -> tuple[int, dict]:
    done = run_ronde("mission", *request, "--connect", launch.hub, "--timeout", str(timeout))
    return done.returncode, json.loads(done.stdout or "{}")


@pytest.mark.timeout(120)
def test_status_then_cancel_a_task(tmp_path: Path) -> None:
    mission = tmp_path / "two.mission"
    mission.write_text(MISSION)
    places = ["--places", str(DEMO_BUILDING), "--start", "corridor-2"]
    with Launch() as launch:
        sim = ["sim", *places, "--expect", "supervisor", "--realtime", "4"]
        launch.start("sim", sim, hub=True)
        launch.start("supervisor", ["supervisor", *places, "--mission", str(mission)])
        code, status = _mission(launch, timeout=20.0)  # status, the default; while it starts
        assert code == 0 and status["ok"] and not status["finished"] and status["t"] >= 0.0
        assert [g["task"] for g in status["goals"]] == ["t1"] * 3 + ["t2"] * 3
        code, refused = _mission(launch, "cancel", "t3")
        assert code == 2 and "no task 't3' in the mission" in refused["error"]
        code, refused = _mission(launch, "dance")
        assert code == 2 and "expected 'status', 'cancel' or 'cancel TASK'" in refused["error"]
        code, cancelled = _mission(launch, "cancel", "t1")
        assert code == 0 and cancelled == {"ok": True, "command": "cancel", "tasks": ["t1"]}
        for _ in range(100):
            goals = _mission(launch, "status")[1]["goals"]
            if all(g["status"] == "evaluated" for g in goals if g["task"] == "t1"):
                break
            time.sleep(0.1)
        assert {(g["verdict"], g["reason"]) for g in goals if g["task"] == "t1"} == {
            ("failed", "cancelled")
        }
        assert all(g["verdict"] == "none" for g in goals if g["task"] == "t2")
        assert launch.failed() == {}
