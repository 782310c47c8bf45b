"""The supervisor's journal file (docs/runs.md, "The supervisor's journal"): SQLite in WAL
mode, one file for every robot of a run, each robot's rows its own.

It holds each robot's mission as its supervisor planned it (the plan, every task's window
end), every change of a goal's state (every slot of its goal fact, ronde.supervisor.resume)
with the sim time it was made at, and the last sim time the supervisor journaled. Each
write is one transaction, committed before the supervisor acts on it, so that a supervisor
killed at any moment leaves a journal it can resume from.
"""

from __future__ import annotations

import contextlib
import sqlite3
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import msgspec

from ronde.diagnostics import InvalidInput
from ronde.missions.planner import Plan
from ronde.supervisor.resume import GoalState

BUSY_WAIT = 10.0  # s a write waits for another robot's supervisor to finish its own
SCHEMA = """
create table if not exists mission (
    robot text primary key, plan text not null, windows text not null, t real not null);
create table if not exists goal (
    robot text not null, seq integer not null, t real not null, id text not null,
    state text not null, primary key (robot, seq));
"""


@dataclass(frozen=True)
class Journaled:
    """One robot's journal as it was left."""

    plan: Plan
    windows: dict[str, float]  # task id -> the end of its window, s
    t: float  # the last sim time journaled
    goals: list[GoalState]  # each goal's last state, in the order they were first journaled


class Journal:
    """One robot's rows of the journal at `path` (created if it does not exist). A file that
    is not a journal raises InvalidInput naming it."""

    def __init__(self, path: Path, robot: str) -> None:
        self.path = path
        self.robot = robot
        self._seq = 0
        try:
            self._db = sqlite3.connect(path, timeout=BUSY_WAIT, isolation_level=None)
        except sqlite3.Error as exc:
            raise InvalidInput.single(path, f"cannot open the journal: {exc}") from None
        try:
            self._db.execute("pragma journal_mode=wal")
            self._db.execute("pragma synchronous=normal")  # WAL: durable across a process kill
            self._db.executescript(SCHEMA)
            (seq,) = self._db.execute(
                "select coalesce(max(seq), 0) from goal where robot = ?", (robot,)
            ).fetchone()
        except sqlite3.DatabaseError as exc:
            self._db.close()
            raise InvalidInput.single(path, f"not a supervisor journal: {exc}") from None
        self._seq = int(seq)

    def read(self) -> Journaled | None:
        """The robot's journal; None when it holds no mission for the robot. A row the
        journal cannot have written raises InvalidInput naming the file and the row."""
        row = self._db.execute(
            "select plan, windows, t from mission where robot = ?", (self.robot,)
        ).fetchone()
        if row is None:
            return None
        try:
            plan = msgspec.json.decode(row[0], type=Plan)
            windows = msgspec.json.decode(row[1], type=dict[str, float])
        except msgspec.ValidationError as exc:
            raise InvalidInput.single(self.path, f"{self.robot}'s mission: {exc}") from None
        last: dict[str, GoalState] = {}
        for seq, state in self._db.execute(
            "select seq, state from goal where robot = ? order by seq", (self.robot,)
        ):
            try:
                goal = msgspec.json.decode(state, type=GoalState)
            except msgspec.ValidationError as exc:
                where = f"{self.robot}'s goal row {seq}"
                raise InvalidInput.single(self.path, f"{where}: {exc}") from None
            last[goal.id] = goal
        return Journaled(plan, windows, float(row[2]), list(last.values()))

    def begin(self, plan: Plan, windows: Mapping[str, float], goals: Sequence[GoalState]) -> None:
        """A new mission for the robot: its plan, its tasks' window ends and its goals as
        formulated, replacing whatever the robot's rows held."""
        with self._transaction():
            self._db.execute("delete from goal where robot = ?", (self.robot,))
            self._db.execute(
                "insert or replace into mission (robot, plan, windows, t) values (?, ?, ?, 0.0)",
                (self.robot, msgspec.json.encode(plan), msgspec.json.encode(dict(windows))),
            )
            self._seq = 0
            self._insert(0.0, goals)

    def write(self, t: float, goals: Sequence[GoalState] = ()) -> None:
        """The goals' new states at sim time t (none: only that the supervisor got to t, in
        one statement, a transaction of its own)."""
        if not goals:
            self._reached(t)
            return
        with self._transaction():
            self._insert(t, goals)
            self._reached(t)

    def close(self) -> None:
        self._db.close()

    def _reached(self, t: float) -> None:
        self._db.execute("update mission set t = ? where robot = ?", (t, self.robot))

    def _insert(self, t: float, goals: Sequence[GoalState]) -> None:
        rows = []
        for goal in goals:
            self._seq += 1
            rows.append((self.robot, self._seq, t, goal.id, msgspec.json.encode(goal)))
        self._db.executemany(
            "insert into goal (robot, seq, t, id, state) values (?, ?, ?, ?, ?)", rows
        )

    @contextlib.contextmanager
    def _transaction(self) -> Iterator[None]:
        self._db.execute("begin immediate")
        try:
            yield
        except BaseException:
            self._db.execute("rollback")
            raise
        self._db.execute("commit")


def remove(path: Path) -> None:
    """Remove a journal and its WAL files, for a run that starts anew."""
    for suffix in ("", "-wal", "-shm"):
        Path(f"{path}{suffix}").unlink(missing_ok=True)
