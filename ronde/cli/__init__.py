"""The `ronde` command line: one typer app, commands grouped by what they work on."""

from __future__ import annotations

import gc
import os
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager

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


@contextmanager
def starting() -> Iterator[None]:
    """A command's start-up without Python's cyclic garbage collector: importing modules and
    reading YAML allocate much and free little, and the collector's passes over them took a
    fifth of `ronde run`'s CPU before it forks its first node."""
    gc.disable()
    try:
        yield
    finally:
        gc.enable()


class CommandError(Exception):
    """A command that cannot do what it was asked: printed as one line, exit 2."""


def main() -> None:
    """Console entry point: user errors print as `file:line:col: field: message`, exit 2.

    The process leaves at once (os._exit) once its output is flushed: every command has
    closed its sessions and files by then, and the interpreter's own teardown took a node
    up to half a second of the one second it has to exit after a SIGTERM."""
    # ronde's linear algebra is on 3x3 matrices: BLAS threads would only cost, and a
    # process that forks its nodes must hold no thread (ronde.launch)
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    code = _exit_code(_run)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def _exit_code(command: Callable[[], None]) -> int:
    """What `command` exits with, as the interpreter would: a message given to sys.exit is
    printed to stderr and exits 1."""
    try:
        command()
    except SystemExit as exc:
        if exc.code is None or isinstance(exc.code, int):
            return exc.code or 0
        print(exc.code, file=sys.stderr)
        return 1
    return 0


def _run() -> None:
    from ronde.bus import BusError
    from ronde.cli import missions, perception, places, robot, run, traffic  # noqa: F401
    from ronde.cli.options import with_optional_values
    from ronde.wire import WireError

    try:
        app(args=with_optional_values(sys.argv[1:]))
    except InvalidInput as exc:
        for diagnostic in exc.diagnostics:
            errors.print(f"[red]error[/red]: {escape(str(diagnostic))}")
        sys.exit(INVALID)
    except (CommandError, BusError, WireError) as exc:
        errors.print(f"[red]error[/red]: {escape(str(exc))}")
        sys.exit(INVALID)
