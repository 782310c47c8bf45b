"""Errors in what a user wrote, each naming where (file:line:column, field) and what."""

from __future__ import annotations

import difflib
from dataclasses import dataclass
from pathlib import Path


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


def did_you_mean(name: str, known: list[str]) -> str:
    """A hint after an unknown name: the closest known one, else the known ones, else ''."""
    close = difflib.get_close_matches(name, known, n=1, cutoff=0.5)
    if close:
        return f" (did you mean {close[0]!r}?)"
    return f" (known: {', '.join(sorted(known))})" if known else ""
