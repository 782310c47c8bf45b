"""The `ronde` command line: one typer app, commands grouped by what they work on."""

from __future__ import annotations

import sys

import typer
from rich.console import Console
from rich.markup import escape

from ronde.diagnostics import InvalidInput

app = typer.Typer(
    name="ronde",
    help="Mission supervisor for indoor surveillance robots.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
errors = Console(stderr=True, highlight=False, soft_wrap=True)
INVALID = 2


class CommandError(Exception):
    """A command that cannot do what it was asked: printed as one line, exit 2."""


def main() -> None:
    """Console entry point: user errors print as `file:line:col: field: message`, exit 2."""
    from ronde.bus import BusError
    from ronde.cli import missions, perception, places, robot, run  # noqa: F401  (the commands)
    from ronde.wire import WireError

    try:
        app()
    except InvalidInput as exc:
        for diagnostic in exc.diagnostics:
            errors.print(f"[red]error[/red]: {escape(str(diagnostic))}")
        sys.exit(INVALID)
    except (CommandError, BusError, WireError) as exc:
        errors.print(f"[red]error[/red]: {escape(str(exc))}")
        sys.exit(INVALID)
