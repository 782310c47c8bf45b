"""YAML syntax errors told in a user's words (docs/files.md §1): a tab, which YAML forbids where it
indents; a line whose indent breaks the block it is in, naming that block's key and the
indent its keys have; a value holding ': ' unquoted. Any other syntax error keeps the
parser's own words.

The block structure is read from the lines before the error, as YAML's block style is
written: a key's block is the deeper lines after it; a `- ` starts a list item; the lines of
a `|` or `>` text belong to its key.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace

TAB_PROBLEM = "found character '\\t' that cannot start any token"
COLON_PROBLEM = "mapping values are not allowed here"
BLOCK_PROBLEMS = ("expected <block end>", COLON_PROBLEM)
_KEY = re.compile(r"""(?P<key>"[^"]*"|'[^']*'|[^\s#'"][^#]*?):(?:\s+|$)(?P<rest>.*)$""")
_TEXT_BLOCK = re.compile(r"^[|>][-+0-9]*\s*(#.*)?$")


@dataclass(frozen=True)
class _Level:
    """An open block: a key, or a list item's dash, at its column (0-based)."""

    indent: int
    line: int  # 1-based
    key: str | None  # None for a list item
    valued: bool  # whether its value is on its own line
    text: bool = False  # whether that value starts a `|` or `>` text on the lines below


def user_words(problem: str, text: str, line: int) -> str | None:
    """The syntax error `problem` at the 1-based `line` of `text` in a user's words, or None
    when the parser's own are the best there are."""
    lines = text.split("\n")
    if not 1 <= line <= len(lines):
        return None
    written = lines[line - 1]
    if problem == TAB_PROBLEM:
        if "\t" in written and not written[: written.index("\t")].strip(" "):
            return "a tab indents this line: YAML forbids tabs in indentation; indent with spaces"
        return "a tab: YAML forbids tabs here; use spaces"
    if problem.startswith(BLOCK_PROBLEMS):
        found = _bad_indent(lines, line)
        if found is None and problem == COLON_PROBLEM:
            return "a ': ' inside a value: quote the value (\"...\") if it holds one"
        return found
    return None


def _bad_indent(lines: list[str], line: int) -> str | None:
    """How the indent of `line` breaks the block it is in, if it does."""
    open_ = _open_levels(lines[: line - 1])
    found = _levels(lines[line - 1], line)
    if not open_ or not found:
        return None
    indent, last = found[0].indent, open_[-1]
    what = f"{found[0].key!r}" if found[0].key is not None else "this list item"
    if indent > last.indent and last.valued:
        deeper = f"{last.key!r}" if last.key is not None else "the list item"
        outer = [level for level in open_ if level.indent < last.indent]
        return (
            f"bad indent: {what} ({_spaces(indent)}) breaks {_block(outer)}: it is deeper"
            f" than {deeper} on line {last.line} ({_spaces(last.indent)}), whose value is on"
            " that line"
        )
    if indent < last.indent and all(level.indent != indent for level in open_):
        inner = next(level for level in open_ if level.indent > indent)
        parts = "items" if inner.key is None else "keys"
        return (
            f"bad indent: {what} ({_spaces(indent)}) breaks"
            f" {_block(open_[: open_.index(inner)])}, whose {parts} are indented"
            f" {_spaces(inner.indent)}"
        )
    return None


def _block(outer: list[_Level]) -> str:
    """The block whose levels open around a line are `outer`, in words."""
    if not outer:
        return "the top level"
    owner = outer[-1]
    if owner.key is not None:
        return f"the block of {owner.key!r} (line {owner.line})"
    keys = [level.key for level in outer if level.key is not None]
    of = f"{keys[-1]!r} " if keys else ""
    return f"the block of the {of}item on line {owner.line}"


def _spaces(count: int) -> str:
    return f"{count} space{'' if count == 1 else 's'}"


def _open_levels(lines: list[str]) -> list[_Level]:
    """The blocks still open after `lines`, outermost first."""
    open_: list[_Level] = []
    text_of: int | None = None  # inside a | or > text: the indent of its key
    for number, written in enumerate(lines, start=1):
        stripped = written.lstrip(" ")
        if not stripped or stripped.startswith("#"):
            continue
        if text_of is not None and len(written) - len(stripped) > text_of:
            continue
        text_of = None
        found = _levels(written, number)
        if not found:
            continue
        open_ = [level for level in open_ if level.indent < found[0].indent] + found
        if found[-1].text:
            text_of = found[-1].indent
    return open_


def _levels(written: str, number: int) -> list[_Level]:
    """The blocks a line opens: a level per `- ` it starts with, and one for its key."""
    found = []
    column = len(written) - len(written.lstrip(" "))
    rest = written[column:]
    while rest == "-" or rest.startswith("- "):
        after = rest[1:].lstrip(" ")
        found.append(_Level(column, number, None, True))
        column += len(rest) - len(after)
        rest = after
    key = _KEY.match(rest)
    if key is not None:
        rest = key.group("rest")
        found.append(_Level(column, number, key.group("key").strip("'\""), False))
    if not found:
        return found
    value = rest.split(" #", 1)[0].strip()
    text = bool(_TEXT_BLOCK.match(value))
    valued = bool(value) and not value.startswith("#") and not _anchor_only(value) and not text
    found[-1] = replace(found[-1], valued=valued, text=text)
    return found


def _anchor_only(value: str) -> bool:
    """Whether a key's value is only an anchor or a tag, its content on the lines below."""
    return all(part.startswith(("&", "!")) for part in value.split())
