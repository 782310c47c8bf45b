"""The supervisor's journal: the resume decision (pure), the SQLite file, and a core on the
shipped rule files taking up a mission from what another core journaled."""

from __future__ import annotations

import dataclasses
import sqlite3
from pathlib import Path

import pytest
from test_supervisor_core import RING, TWO_VISITS, observe, run, supervisor

from ronde.demo import DEMO_BUILDING
from ronde.diagnostics import InvalidInput
from ronde.supervisor.core import SupervisorCore
from ronde.supervisor.journal import Journal, remove
from ronde.supervisor.resume import DOWN, GoalState, resume

from helpers import run_ronde

WHERE = {name: (place.x, place.y) for name, place in RING.places.items()}
WINDOWS = {"t1": 120.0, "t2": 270.0}


def state(id: str, task: str, kind: str, status: str, *places: str, **slots: object) -> GoalState:
    goal = GoalState(id, task, kind, places, None, 0.0, 10.0, "none", id, 1, (), status, "none", "")
    return dataclasses.replace(goal, **slots)  # type: ignore[arg-type]


def resumed(goals: list[GoalState], since: float, now: float, at=(0.0, 0.0)) -> list[GoalState]:
    return resume(goals, WINDOWS, since, now, at, WHERE)


def test_an_evaluated_goal_keeps_its_verdict_even_past_its_window() -> None:
    done = state("g1", "t1", "route", "evaluated", "a", "b", "c", verdict="done", reason="done")
    assert resumed([done], since=100.0, now=200.0) == [done]


def test_a_goal_of_a_task_whose_window_ended_while_down_fails_for_that_reason() -> None:
    goals = [
        state("g3", "t1", "hold", "dispatched", "c"),
        state("g4", "t2", "route", "formulated", "c", "b", "a"),
    ]
    hold, route = resumed(goals, since=100.0, now=130.0)
    assert (hold.status, hold.verdict, hold.reason) == ("evaluated", "failed", DOWN)
    assert route == goals[1]  # its window is still to come


def test_a_window_that_ended_before_the_supervisor_stopped_is_not_its_fault() -> None:
    late = state("g4", "t1", "route", "formulated", "c", "b", "a")
    assert resumed([late], since=125.0, now=130.0) == [late]


def test_a_goal_under_way_goes_back_to_selected_and_a_driven_route_starts_from_the_robot() -> None:
    goals = [
        state("g1", "t2", "wait", "dispatched", "a"),
        state("g2", "t2", "route", "expanded", "a", "b", "c"),
        state("g3", "t2", "route", "dispatched", "a", "b", "c"),
    ]
    wait, expanded, driven = resumed(goals, since=100.0, now=130.0, at=(10.5, 6.0))
    assert (wait.status, expanded.status, driven.status) == ("selected",) * 3
    assert expanded.on == () and expanded.places == ("a", "b", "c")
    assert driven.on == ("b", "c") and driven.places == ("a", "b", "c")


def test_the_journal_keeps_each_goals_last_state_and_its_robots_apart(tmp_path: Path) -> None:
    path = tmp_path / "journal.sqlite"
    core = supervisor(TWO_VISITS)
    r1, r2 = Journal(path, "r1"), Journal(path, "r2")
    assert r1.read() is None
    r1.begin(core.plan, core.windows, core.journal_changes())
    for _ in run(core, 60.0):
        pass
    r1.write(60.0, core.journal_changes())
    r1.write(61.0)
    r1.close()
    again = Journal(path, "r1").read()
    assert again is not None and r2.read() is None
    assert again.plan == core.plan and again.windows == WINDOWS and again.t == 61.0
    assert [(g.id, g.status) for g in again.goals] == [
        ("g1", "evaluated"),
        ("g2", "dispatched"),
        *[(f"g{n}", "formulated") for n in (3, 4, 5, 6)],
    ]
    with sqlite3.connect(path) as db:
        assert db.execute("pragma journal_mode").fetchone() == ("wal",)
    remove(path)
    assert list(tmp_path.iterdir()) == []


def test_a_file_that_is_no_journal_is_refused_by_name(tmp_path: Path) -> None:
    path = tmp_path / "notes.txt"
    path.write_text("not a database, " * 100)
    with pytest.raises(InvalidInput, match=r"notes\.txt: not a supervisor journal"):
        Journal(path, "r1")


def journaled(core: SupervisorCore, until: float) -> list[GoalState]:
    """Step the core up to `until`, keeping each goal's last journaled state."""
    last = {goal.id: goal for goal in core.journal_changes()}
    for _ in run(core, until):
        last.update((goal.id, goal) for goal in core.journal_changes())
    return list(last.values())


def test_a_core_on_the_shipped_rules_resumes_without_redoing_a_finished_task() -> None:
    goals = journaled(supervisor(TWO_VISITS), 150.0)  # t1 done, on its way back for t2
    core = supervisor(TWO_VISITS)
    core.resume(goals, 150.0, observe(151.0))
    events = [e for _, out in run(core, 300.0, start=151.0) for e in out.events]
    verdicts = {"g1": "done", "g2": "done", "g3": "done"}
    assert events[0].kind == "resumed"
    assert events[0].detail == {"since": 150.0, "goals": 6, "verdicts": verdicts}
    assert core.finished
    assert [(g.id, g.verdict) for g in core.goals()] == [(f"g{n}", "done") for n in range(1, 7)]
    redone = {e.detail["goal"] for e in events if e.kind == "goal"}
    assert redone == {"g4", "g5", "g6"}  # g4 again from where the robot stands


def test_a_core_resumed_after_a_window_passed_fails_that_task_and_goes_on() -> None:
    goals = journaled(supervisor(TWO_VISITS), 100.0)  # holding at c for t1
    core = supervisor(TWO_VISITS)
    core.resume(goals, 100.0, observe(200.0))
    events = [e for _, out in run(core, 300.0, start=200.0) for e in out.events]
    told = [(e.detail["goal"], e.detail.get("reason")) for e in events if e.kind == "goal"]
    assert told[0] == ("g3", DOWN)
    assert [(g.id, g.verdict) for g in core.goals()] == [
        ("g1", "done"),
        ("g2", "done"),
        ("g3", "failed"),
        ("g4", "done"),
        ("g5", "done"),
        ("g6", "done"),
    ]
    assert core.finished


@pytest.mark.processes
def test_a_journal_the_supervisor_cannot_use_exits_2_naming_it(tmp_path: Path) -> None:
    mission = tmp_path / "one.mission"
    mission.write_text("be at corridor-3 during 00:01:00-00:01:30\n")
    places = ["--places", DEMO_BUILDING, "--start", "corridor-2", "--mission", mission]
    places += ["--connect", "tcp/127.0.0.1:1"]  # refused before any session opens
    journal = tmp_path / "journal.sqlite"
    core = supervisor(TWO_VISITS)  # another mission, on another building
    Journal(journal, "r1").begin(core.plan, core.windows, core.journal_changes())
    done = run_ronde("supervisor", *places, "--journal", journal)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    assert f"{journal}: the journal holds another mission for r1" in done.stderr
    notes = tmp_path / "notes.sqlite"
    notes.write_text("not a database, " * 100)
    done = run_ronde("supervisor", *places, "--journal", notes)
    assert done.returncode == 2 and f"{notes}: not a supervisor journal" in done.stderr
