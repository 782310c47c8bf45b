"""The supervisor's mission queryable through real processes: `ronde mission` asks for the
status and cancels a task; a bad request gets exit 2 and changes nothing."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest

from ronde import wire
from ronde.bus import open_session, peer_options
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


LIFECYCLE = {"formulated", "selected", "expanded", "committed", "dispatched", "finished"}


@pytest.mark.timeout(180)
def test_status_asked_without_pause_during_a_mission_is_always_answered_whole(
    tmp_path: Path,
) -> None:
    """The status is built on the supervisor's loop, between two steps: each reply is a
    whole picture of one moment, its time never going back, `finished` true exactly when
    every goal is evaluated."""
    mission = tmp_path / "two.mission"
    mission.write_text(MISSION)
    places = ["--places", str(DEMO_BUILDING), "--start", "corridor-2"]
    replies = []
    with Launch() as launch:
        sim = launch.start("sim", ["sim", *places, "--expect", "supervisor"], hub=True)
        launch.start("supervisor", ["supervisor", *places, "--mission", str(mission)])
        with open_session(peer_options(connect=(launch.hub,))) as session:
            while sim.poll() is None:
                for reply in session.get(wire.Keys("r1").mission, payload=b"status", timeout=5.0):
                    assert reply.ok is not None
                    replies.append(json.loads(reply.ok.payload.to_bytes()))
        assert sim.wait(timeout=10) == 0
    assert len(replies) >= 50
    times = [reply["t"] for reply in replies]
    assert times == sorted(times) and times[-1] > 300.0
    for reply in replies:
        ids = [g["id"] for g in reply["goals"]]  # the plan's, then any retry the rules made
        assert reply["ok"] and ids[:6] == [f"g{n}" for n in range(1, 7)]
        evaluated = [g["status"] == "evaluated" for g in reply["goals"]]
        assert reply["finished"] == all(evaluated)
        assert reply["degraded"] is False  # flown without perception: none was lost
        for goal in reply["goals"]:
            assert goal["status"] in LIFECYCLE | {"evaluated"}
            assert (goal["verdict"] != "none") == (goal["status"] == "evaluated"), goal
