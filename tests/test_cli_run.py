"""`ronde run` refuses what it cannot fly before it starts a single process; `--explain`
says why goals never ran."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest

from ronde.recording import read_recording

from helpers import DATA, SCENARIOS, run_ronde, start_ronde

pytestmark = pytest.mark.processes

MISSIONS = DATA / "missions"


def test_an_infeasible_mission_exits_2_with_its_reasons(tmp_path: Path) -> None:
    done = run_ronde(
        "run", str(MISSIONS / "late.mission"), "--start", "corridor-1", "--out", str(tmp_path)
    )
    assert done.returncode == 2
    assert "infeasible" in done.stderr and "robotics-door cannot be reached" in done.stderr
    assert not (tmp_path / "run.mcap").exists()


def test_a_bad_task_file_exits_2_naming_the_lines(tmp_path: Path) -> None:
    done = run_ronde("run", str(MISSIONS / "typos.mission"), "--out", str(tmp_path))
    assert done.returncode == 2
    for line in (2, 3, 4, 5):
        assert f"typos.mission:{line}:" in done.stderr
    assert "Traceback" not in done.stderr


def test_bad_places_start_seed_world_and_rules_exit_2(tmp_path: Path) -> None:
    mission = MISSIONS / "patrol.mission"
    for args in (
        ["--places", str(DATA / "places" / "many-errors.yaml")],
        ["--start", "nowhere"],
        ["--seed", "-1"],
        ["--rules", str(DATA / "rules" / "broken")],
        ["--rules", str(DATA / "rules" / "nowhere")],
        ["--world", str(DATA / "world" / "bad.yaml")],
    ):
        done = run_ronde("run", str(mission), *args, "--out", str(tmp_path))
        assert done.returncode == 2, (args, done.stderr)
        assert "Traceback" not in done.stderr, args


def test_an_out_folder_that_is_a_file_exits_2_naming_it(tmp_path: Path) -> None:
    taken = tmp_path / "taken"
    taken.write_text("a user's file")
    scenario = next(SCENARIOS.glob("*.yaml"))
    for command in (["run", str(MISSIONS / "patrol.mission")], ["scenario", str(scenario)]):
        done = run_ronde(*command, "--out", str(taken))
        assert done.returncode == 2, (command, done.stderr)
        assert done.stderr == f"error: --out: cannot write {taken}: File exists\n", command
    assert taken.read_text() == "a user's file"


def test_explain_says_why_goals_were_never_dispatched(tmp_path: Path) -> None:
    scenario = SCENARIOS / "doors-locked.scenario.yaml"
    done = run_ronde("scenario", str(scenario), "--out", str(tmp_path), "--explain", timeout=600)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    lines = " ".join(done.stdout.split())  # the table wraps long lines
    for goal in ("g2", "g3"):
        assert f"r1: {goal} (t1 be-at lab-vision): not dispatched: never reached" in lines


def _children(pid: int) -> list[int]:
    try:
        return [int(c) for c in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []


def _command_line(pid: int) -> bytes:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return b""


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _nodes(run: subprocess.Popen[bytes]) -> list[int]:
    """The run's three node processes (sim, perception, supervisor) and its drawing
    process, forked from it."""
    nodes: list[int] = []
    for _ in range(200):
        nodes = [pid for pid in _children(run.pid) if b"ronde" in _command_line(pid)]
        if len(nodes) == 4:
            break
        time.sleep(0.05)
    assert len(nodes) == 4
    return nodes


def test_a_sigterm_to_the_run_stops_its_node_processes_too(tmp_path: Path) -> None:
    run = start_ronde(
        "run",
        "--realtime",
        "1",
        "--out",
        tmp_path,
        "--listen",
        "tcp/127.0.0.1:0",
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    nodes = _nodes(run)
    run.send_signal(signal.SIGTERM)
    assert run.wait(timeout=10) == 128 + signal.SIGTERM
    assert not [pid for pid in nodes if _alive(pid)]
    stderr = run.stderr.read().decode()
    assert "Traceback" not in stderr
    assert "interrupted by SIGTERM" in stderr


def test_ctrl_c_stops_the_run_and_says_what_it_left_and_where(tmp_path: Path) -> None:
    out = tmp_path / "run"
    run = start_ronde(
        "run",
        "--realtime",
        "--out",
        out,
        "--listen",
        "tcp/127.0.0.1:0",
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,  # its own process group, as a terminal's foreground job
    )
    nodes = _nodes(run)
    for _ in range(600):  # until the sim has begun recording
        if (out / "run.mcap").exists():
            break
        time.sleep(0.05)
    os.killpg(run.pid, signal.SIGINT)  # what Ctrl-C does: the run and its nodes get SIGINT
    assert run.wait(timeout=15) == 130
    assert not [pid for pid in nodes if _alive(pid)]
    stderr = " ".join(run.stderr.read().decode().split())
    assert "Traceback" not in stderr
    assert "interrupted by SIGINT at sim 00:00:" in stderr
    assert (
        "stopped the nodes sim, r1-perception, r1-supervisor; no report or picture written"
        in stderr
    )
    left = stderr.split(f"left in {out}: ")[1].split(", ")
    assert "run.mcap" in left and "logs/r1-supervisor.log" in left
    assert all((out / name).is_file() for name in left)
    assert not (out / "report.json").exists()
    list(read_recording(out / "run.mcap"))  # a readable file, however early the run stopped


def test_a_mission_on_the_demo_building_starts_at_the_dock(tmp_path: Path) -> None:
    mission = tmp_path / "dock.mission"
    mission.write_text("be at dock during +0s-+1s\n")  # from anywhere else: infeasible
    # --realtime without a factor, before another option and the mission: factor 1
    hub = ["--listen", "tcp/127.0.0.1:0"]
    done = run_ronde("run", "--realtime", "--out", tmp_path / "run", *hub, mission, timeout=120)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    report = json.loads((tmp_path / "run" / "report.json").read_text())
    assert report["robots"]["r1"]["start"] == "dock"
    assert report["success"] is True
