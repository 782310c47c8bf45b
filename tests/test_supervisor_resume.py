"""A supervisor SIGKILLed in the middle of its mission, and a new supervisor process started
on its journal: the task it had finished keeps its verdict and is not flown again, the
rest is flown, and every goal's verdict is told once on `supervisor/events`; with the sim
paced on the wall clock (running on while no supervisor is up), the task whose window
passed meanwhile fails for that reason."""

from __future__ import annotations

import json
import os
import queue
import signal
import sqlite3
import time
from pathlib import Path
from typing import Any

import pytest

from ronde import wire
from ronde.bus import open_session, peer_options
from ronde.demo import DEMO_BUILDING
from ronde.launch import Launch
from ronde.supervisor.journal import Journal
from ronde.supervisor.resume import DOWN

pytestmark = pytest.mark.processes

MISSION = """\
be at corridor-3 during 00:00:30-00:00:40
be at corridor-4 during 00:01:20-00:01:30
be at dock during 00:02:30-00:02:40
"""


def _goals(journal: Path) -> dict[str, tuple[str, str]]:
    """Each goal's task and status, as the journal last has it ({} before it is begun)."""
    if not journal.exists():
        return {}
    found = Journal(journal, "r1").read()
    return {} if found is None else {goal.id: (goal.task, goal.status) for goal in found.goals}


@pytest.mark.timeout(240)
def test_a_supervisor_killed_mid_mission_is_resumed_from_its_journal(tmp_path: Path) -> None:
    mission, journal = tmp_path / "three.mission", tmp_path / "journal.sqlite"
    mission.write_text(MISSION)
    places = ["--places", str(DEMO_BUILDING), "--start", "corridor-2"]
    supervise = ["supervisor", *places, "--mission", str(mission), "--journal", str(journal)]
    told: queue.SimpleQueue[wire.SupervisorEvent] = queue.SimpleQueue()
    with Launch(log_dir=tmp_path / "logs") as launch:
        expect = ["--expect", "perception", "--expect", "supervisor"]
        sim = launch.start("sim", ["sim", *places, *expect], hub=True)
        launch.start("perception", ["perception", "--places", str(DEMO_BUILDING)])
        first = launch.start("supervisor", supervise)
        with open_session(peer_options(connect=(launch.hub,))) as session:
            session.declare_subscriber(
                wire.Keys("r1").supervisor_events,
                lambda s: told.put(wire.decode(s.payload.to_bytes(), wire.SupervisorEvent)),
            )
            deadline = time.monotonic() + 120.0
            while _goals(journal).get("g3") != ("t1", "evaluated"):  # t1 done, t2 under way
                assert time.monotonic() < deadline and first.poll() is None
                time.sleep(0.05)
            os.kill(first.pid, signal.SIGKILL)
            assert first.wait(timeout=10) == -signal.SIGKILL
            second = launch.start("supervisor-again", supervise)
            assert sim.wait(timeout=180) == 0  # the resumed supervisor finished the mission
            assert second.wait(timeout=10) == 0
            time.sleep(0.5)  # the last events on their way
    events = []
    while not told.empty():
        events.append(told.get())
    logs = {path.name: path.read_text() for path in (tmp_path / "logs").iterdir()}
    resumed = [i for i, e in enumerate(events) if e.kind == "resumed"]
    assert len(resumed) == 1, logs
    since, repeated = events[resumed[0]].detail["since"], events[resumed[0]].detail["verdicts"]
    evaluated = [
        (e.detail["goal"], e.detail["verdict"])
        for e in events
        if e.kind == "goal" and e.detail["status"] == "evaluated"
    ]
    assert len(evaluated) == len(dict(evaluated)), "a goal's verdict was told twice"
    final = Journal(journal, "r1").read()
    assert final is not None
    verdicts = {goal.id: goal.verdict for goal in final.goals}
    assert {**repeated, **dict(evaluated)} == verdicts  # every verdict told
    assert repeated == {goal: verdicts[goal] for goal in ("g1", "g2", "g3")}
    t1 = {goal.id for goal in final.goals if goal.task == "t1"}
    assert all(verdicts[goal] == "done" for goal in t1)
    after = events[resumed[0] :]
    assert not [e for e in after if e.kind == "goal" and e.task == "t1"], "t1 was flown again"
    with sqlite3.connect(journal) as db:
        rows = db.execute("select t, state from goal where robot = 'r1' order by seq").fetchall()
    again = [json.loads(state) for t, state in rows if t > since]
    assert {g["status"] for g in again if g["task"] == "t1"} == {"evaluated"}
    for goal in final.goals:  # flown on, or (the sim dropped the killed supervisor and ran
        # on without it) its window passed while no supervisor was up
        assert goal.verdict == "done" or goal.reason == DOWN, (goal, logs)
    assert "supervisor (r1): joined the sim's lockstep" in logs["supervisor-again.log"]


LATE = """\
be at corridor-3 during 00:00:30-00:00:40
be at corridor-4 during 00:01:20-00:01:30
be at dock during 00:03:30-00:03:40
"""


def _sim_time(session: Any) -> float:
    status = wire.encode(wire.LockstepRequest(op="status", node="test"))
    for reply in session.get(wire.Keys("r1").lockstep, payload=status, timeout=1.0):
        if reply.ok is not None:
            return wire.decode(reply.ok.payload.to_bytes(), wire.Reply).t or 0.0
    return 0.0


@pytest.mark.timeout(300)
def test_a_task_whose_window_passed_while_no_supervisor_was_up_fails_for_that(
    tmp_path: Path,
) -> None:
    """The sim paced on the wall clock runs on while no supervisor is up: the task whose
    window passed meanwhile fails, the ones before and after it do not."""
    mission, journal = tmp_path / "three.mission", tmp_path / "journal.sqlite"
    mission.write_text(LATE)
    places = ["--places", str(DEMO_BUILDING), "--start", "corridor-2"]
    supervise = ["supervisor", *places, "--mission", str(mission), "--journal", str(journal)]
    with Launch(log_dir=tmp_path / "logs") as launch:
        expect = ["--expect", "perception", "--expect", "supervisor", "--realtime", "4"]
        sim = launch.start("sim", ["sim", *places, *expect], hub=True)
        launch.start("perception", ["perception", "--places", str(DEMO_BUILDING)])
        first = launch.start("supervisor", supervise)
        with open_session(peer_options(connect=(launch.hub,))) as session:
            deadline = time.monotonic() + 120.0
            while _goals(journal).get("g3") != ("t1", "evaluated"):
                assert time.monotonic() < deadline and first.poll() is None
                time.sleep(0.1)
            os.kill(first.pid, signal.SIGKILL)
            assert first.wait(timeout=10) == -signal.SIGKILL
            while _sim_time(session) <= 90.0:  # t2's window ends with no supervisor up
                assert time.monotonic() < deadline
                time.sleep(0.1)
        second = launch.start("supervisor-again", supervise)
        assert sim.wait(timeout=150) == 0
        assert second.wait(timeout=10) == 0
    final = Journal(journal, "r1").read()
    assert final is not None
    logs = {path.name: path.read_text() for path in (tmp_path / "logs").iterdir()}
    verdicts: dict[str, set[tuple[str, str]]] = {goal.task: set() for goal in final.goals}
    for goal in final.goals:
        verdicts[goal.task].add((goal.verdict, goal.reason if goal.task == "t2" else ""))
    assert verdicts == {"t1": {("done", "")}, "t2": {("failed", DOWN)}, "t3": {("done", "")}}, (
        verdicts,
        logs,
    )
