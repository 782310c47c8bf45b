"""Errors in what a user wrote, each naming where (file:line:column, field) and what."""

from __future__ import annotations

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
