"""Errors in what a user wrote, each naming where (file:line:column, field) and what."""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

CLOSE = 0.6  # how alike (difflib's ratio) a known name must be to be suggested
SHORT = 2  # characters: a name this short is one letter off at 0.5, and suggested from there
KNOWN_SHOWN = 5  # known names listed when none is close


@dataclass(frozen=True)
class Diagnostic:
    """One thing wrong in an input file."""

    file: str
    line: int | None  # 1-based
    column: int | None  # 1-based
    field: str | None  # dotted path of the field, e.g. "places.door-a.x"
    message: str

    def __str__(self) -> str:
        where = self.file
        if self.line is not None:
            where += f":{self.line}"
            if self.column is not None:
                where += f":{self.column}"
        field = f" {self.field}:" if self.field else ""
        return f"{where}:{field} {self.message}"


class InvalidInput(Exception):
    """Raised with every diagnostic found in an input, not just the first."""

    def __init__(self, diagnostics: list[Diagnostic]) -> None:
        self.diagnostics = sorted(
            diagnostics, key=lambda d: (d.file, d.line or 0, d.column or 0, d.field or "")
        )
        super().__init__("\n".join(str(d) for d in self.diagnostics))

    @classmethod
    def single(
        cls,
        file: str | Path,
        message: str,
        line: int | None = None,
        column: int | None = None,
        field: str | None = None,
    ) -> InvalidInput:
        return cls([Diagnostic(str(file), line, column, field, message)])


def read_input(path: Path, max_bytes: int) -> str:
    """The UTF-8 text of a user's input file, refused with a Diagnostic when it is missing,
    unreadable, larger than `max_bytes` or not text (naming the first bad byte)."""
    file = str(path)
    try:
        with path.open("rb") as stream:
            data = stream.read(max_bytes + 1)
    except FileNotFoundError:
        raise InvalidInput.single(file, "no such file") from None
    except OSError as exc:
        raise InvalidInput.single(file, f"cannot read: {exc.strerror or exc}") from None
    if len(data) > max_bytes:
        raise InvalidInput.single(file, f"file too large: more than {max_bytes // 1024} KiB")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        before = data[: exc.start].decode("utf-8")
        line = before.count("\n") + 1
        column = len(before) - (before.rfind("\n") + 1) + 1
        message = f"not UTF-8 text: byte 0x{data[exc.start]:02x} at byte offset {exc.start}"
        raise InvalidInput.single(file, message, line, column) from None


def suggestion(text: str) -> str:
    """The one way ronde suggests what was meant, after what was not: ` (did you mean 'x'?)`."""
    return f" (did you mean {text!r}?)"


def did_you_mean(
    word: str,
    known: Iterable[str],
    *,
    list_known: bool = True,
    written: Mapping[str, str] | None = None,
) -> str:
    """A hint after an unknown word: the suggestion of the closest known one (as `written`
    gives it, if given: `{"be": "be at"}`); else, with `list_known`, up to KNOWN_SHOWN of the
    known ones, ` (known: a, b and 3 more)`; else ''."""
    names = list(known)
    cutoff = CLOSE if len(word) > SHORT else 0.5
    close = difflib.get_close_matches(word, names, n=1, cutoff=cutoff)
    if close:
        return suggestion((written or {}).get(close[0], close[0]))
    if not (list_known and names):
        return ""
    more = f" and {len(names) - KNOWN_SHOWN} more" if len(names) > KNOWN_SHOWN else ""
    return f" (known: {', '.join(names[:KNOWN_SHOWN])}{more})"
