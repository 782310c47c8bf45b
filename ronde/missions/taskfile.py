"""Missions (docs/files.md §3, paper §2.2): a task file read with the grammar in `taskfile.lark`,
one task per line in the paper's phrasing, every mistake reported with its line and column:

    be at door-a during 00:01:00-00:02:00
    survey east-wing during +2m-+6m          # times count from the mission start
    signal intruder within east-wing during 00:00:00-00:10:00
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable
from dataclasses import dataclass
from enum import StrEnum
from functools import cache
from importlib.resources import files
from pathlib import Path

from lark import Lark, Token, Tree, UnexpectedInput, UnexpectedToken

from ronde.diagnostics import Diagnostic, InvalidInput, did_you_mean, read_input, suggestion
from ronde.missions.times import CLOCK, OFFSET, TimeError, format_time, parse_time
from ronde.places.model import PlaceNetwork

MAX_BYTES = 1024 * 1024

# What each terminal of the grammar is, in the words of an error message.
EXPECTED = {
    "BE": "'be at'",
    "SURVEY": "'survey'",
    "SIGNAL": "'signal'",
    "AT": "'at'",
    "WITHIN": "'within'",
    "DURING": "'during'",
    "PLACE": "a place name",
    "REGION": "a region name",
    "EVENT": "an event name (such as intruder)",
    "CLOCK": "a time like 00:01:00",
    "OFFSET": "an offset like +90s",
    "MINUS": "'-' between the start and end times",
    "$END": "the end of the task (one task per line)",
    "<END-OF-FILE>": "the end of the task (one task per line)",
}
KEYWORDS = {
    "BE": "be",
    "SURVEY": "survey",
    "SIGNAL": "signal",
    "AT": "at",
    "WITHIN": "within",
    "DURING": "during",
}
TIMES = {"CLOCK", "OFFSET"}


class TaskKind(StrEnum):
    """The three surveillance tasks of paper §2.2."""

    be_at = "be-at"
    survey = "survey"
    signal = "signal"


@dataclass(frozen=True)
class Window:
    """An interval of time, in seconds from the mission start."""

    start: float
    end: float


@dataclass(frozen=True)
class Task:
    """One line of a task file."""

    id: str  # "t1", "t2", ... in file order
    kind: TaskKind
    window: Window
    place: str | None = None  # be-at
    region: str | None = None  # survey, signal
    event: str | None = None  # signal (e.g. "intruder")
    line: int = 0  # 1-based line in the task file
    text: str = ""  # the task's line as written


@dataclass(frozen=True)
class Mission:
    """The tasks of a task file, in file order."""

    file: str
    tasks: tuple[Task, ...]


def load_mission(path: Path, network: PlaceNetwork | None = None) -> Mission:
    """Read and parse the task file at `path`, its names checked against `network` if given
    (see `parse_mission`)."""
    text = read_input(path, MAX_BYTES).removeprefix("\ufeff")
    return parse_mission(text, str(path), network)


def parse_mission(
    text: str, file: str = "<mission>", network: PlaceNetwork | None = None
) -> Mission:
    """Parse a task file, one task per line; with a network, also refuse the places and regions
    it does not have. Every bad line is reported, not just the first: the names of every line
    that parses are checked even when other lines do not parse."""
    tasks: list[Task] = []
    diagnostics: list[Diagnostic] = []
    numbered = 0
    for number, raw in enumerate(text.split("\n"), start=1):
        line = raw.removesuffix("\r")
        if not line.split("#", 1)[0].strip():
            continue
        numbered += 1
        task = _line_task(line, f"t{numbered}", number, file, network, diagnostics)
        if task is not None:
            tasks.append(task)
    if not numbered:
        diagnostics.append(
            Diagnostic(
                file,
                1,
                1,
                None,
                "empty mission: expected at least one task, such as"
                " 'be at PLACE during 00:01:00-00:02:00'",
            )
        )
    if diagnostics:
        raise InvalidInput(diagnostics)
    return Mission(file, tuple(tasks))


def check_against(mission: Mission, network: PlaceNetwork) -> None:
    """Refuse tasks that name a place or region the network does not have."""
    diagnostics = []
    for task in mission.tasks:
        name = task.place if task.kind is TaskKind.be_at else task.region
        message = _unknown_name(task.kind, name, network)
        if message is not None:
            line, column = _name_position(task)
            diagnostics.append(Diagnostic(mission.file, line, column, None, message))
    if diagnostics:
        raise InvalidInput(diagnostics)


@cache
def _parser() -> Lark:
    """The grammar of `taskfile.lark`, with the times' patterns of ronde.missions.times."""
    grammar = files("ronde.missions").joinpath("taskfile.lark").read_text(encoding="utf-8")
    grammar += f"CLOCK: /{CLOCK.pattern}/\nOFFSET: /{OFFSET.pattern}/\n"
    return Lark(grammar, start="task", parser="lalr", cache=_tables())


def _tables() -> str | bool:
    """Where lark keeps the grammar's parse tables from one command to the next, in the
    user's cache folder (it builds them again when the grammar or lark is not the one they
    were built for): building them took every command that reads a mission 0.025 s of its
    start. False, no keeping, where that folder cannot be made."""
    try:
        home = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
        folder = Path(home) / "ronde"
        folder.mkdir(parents=True, exist_ok=True)
    except (OSError, RuntimeError):  # no home, or not writable
        return False
    return str(folder / "taskfile.lark.tables")


def _line_task(
    line: str,
    id_: str,
    number: int,
    file: str,
    network: PlaceNetwork | None,
    problems: list[Diagnostic],
) -> Task | None:
    """The task of one line; None (with diagnostics) if it is wrong. A line that parses has its
    name checked against the network, if given, even when its window is wrong."""
    try:
        tree = _parser().parse(line)
    except UnexpectedInput as exc:
        problems.append(_syntax_error(exc, line, file, number))
        return None
    if network is not None:
        _check_name(tree, network, file, number, problems)
    return _task(tree, id_, line, number, file, problems)


def _syntax_error(exc: UnexpectedInput, line: str, file: str, number: int) -> Diagnostic:
    """What the parser expected where it stopped, and what it found there instead."""
    expected: set[str] = set(
        exc.expected if isinstance(exc, UnexpectedToken) else getattr(exc, "allowed", ())
    )
    column = exc.column
    if isinstance(exc, UnexpectedToken) and exc.token.type == "$END":
        # lark places the end at the last token: report just after it
        column = exc.token.end_column or column
        got = "the end of the line"
    else:
        word = _word_at(line, column - 1, stop_at_dash=expected <= TIMES)
        got = _quote(word)
        # a keyword is suggested as written in full: `bee` gets 'be at'
        keywords = {
            KEYWORDS[name]: EXPECTED[name].strip("'") for name in expected & KEYWORDS.keys()
        }
        got += did_you_mean(word.lower(), keywords, list_known=False, written=keywords)
    return Diagnostic(file, number, column, None, f"expected {_expected(expected)}, got {got}")


def _expected(terminals: Iterable[str]) -> str:
    words = list(dict.fromkeys(EXPECTED[name] for name in EXPECTED if name in set(terminals)))
    return words[0] if len(words) == 1 else "one of: " + ", ".join(words)


def _word_at(line: str, index: int, stop_at_dash: bool) -> str:
    """The word starting at `index`: up to a space or comment (or `-`, between two times)."""
    match = re.match(r"[^\s#-]+" if stop_at_dash else r"[^\s#]+", line[index:])
    return match.group() if match else line[index : index + 1]


def _quote(word: str) -> str:
    return f"'{word}'" if word.isprintable() else repr(word)


def _task(
    tree: Tree, id_: str, line: str, number: int, file: str, problems: list[Diagnostic]
) -> Task | None:
    """The task a parsed line describes; None (with diagnostics) if its window is wrong."""
    tokens = {token.type: token for token in tree.children if isinstance(token, Token)}
    window = next(child for child in tree.children if isinstance(child, Tree))
    start_token, end_token = (time.children[0] for time in window.children)
    start = _seconds(start_token, number, file, problems)
    end = _seconds(end_token, number, file, problems)
    if start is None or end is None:
        return None
    if end <= start:
        message = f"the window ends at {format_time(end)}, not after its start {format_time(start)}"
        problems.append(Diagnostic(file, number, end_token.column, None, message))
        return None
    names = {"PLACE": "place", "REGION": "region", "EVENT": "event"}
    return Task(
        id=id_,
        kind=_kind(tree),
        window=Window(start, end),
        line=number,
        text=line,
        **{field: str(tokens[name]) for name, field in names.items() if name in tokens},
    )


def _seconds(token: Token, number: int, file: str, problems: list[Diagnostic]) -> float | None:
    """A time token as seconds from the mission start; None (with diagnostics) if invalid."""
    try:
        return parse_time(str(token))
    except TimeError as exc:
        for at, message in exc.problems:
            problems.append(Diagnostic(file, number, token.column + at, None, message))
        return None


def _kind(tree: Tree) -> TaskKind:
    """The kind of task a parsed line is."""
    return TaskKind(tree.data.replace("_", "-"))


def _name_token(tree: Tree, kind: TaskKind) -> Token:
    """The place (be-at) or region (survey, signal) a parsed line names."""
    terminal = "PLACE" if kind is TaskKind.be_at else "REGION"
    return next(t for t in tree.children if isinstance(t, Token) and t.type == terminal)


def _check_name(
    tree: Tree, network: PlaceNetwork, file: str, number: int, problems: list[Diagnostic]
) -> None:
    """Add a diagnostic, where it is written, if a parsed line names a place or region the
    network does not have."""
    kind = _kind(tree)
    token = _name_token(tree, kind)
    message = _unknown_name(kind, str(token), network)
    if message is not None:
        problems.append(Diagnostic(file, number, token.column, None, message))


def _name_position(task: Task) -> tuple[int | None, int | None]:
    """The line and column of the task's place or region name, read again from its text."""
    try:
        tree = _parser().parse(task.text)
    except UnexpectedInput:
        return (task.line or None), None
    return (task.line or None), _name_token(tree, task.kind).column


def _unknown_name(kind: TaskKind, name: str | None, network: PlaceNetwork) -> str | None:
    """Why the place (be-at) or region (survey, signal) a task names is not in the network;
    None when it is."""
    if kind is TaskKind.be_at:
        return _unknown_place(name, network)
    return _unknown_region(name, network, kind)


def _unknown_place(name: str | None, network: PlaceNetwork) -> str | None:
    if name in network.places:
        return None
    if name in network.regions:
        return f"unknown place '{name}': it is a region" + suggestion(f"survey {name}")
    return f"unknown place '{name}'" + did_you_mean(str(name), list(network.places))


def _unknown_region(name: str | None, network: PlaceNetwork, kind: TaskKind) -> str | None:
    if name in network.regions:
        if kind is TaskKind.survey and not network.regions[name]:
            return f"region '{name}' has no places to survey"
        return None
    if name in network.places:
        hint = suggestion(f"be at {name}") if kind is TaskKind.survey else ""
        return f"unknown region '{name}': it is a place{hint}"
    hint = did_you_mean(str(name), list(network.regions)) or " (the network has no regions)"
    return f"unknown region '{name}'" + hint
