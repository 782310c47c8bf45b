"""Fixtures, and the `processes` marker kept true: a test not marked `processes` that starts
Python or `ronde` as a process (in its own body or in a fixture it sets up) fails, so
`pytest -m "not processes"` starts none."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from ronde.launch import free_port

PROGRAMS = {sys.executable, str(Path(sys.executable).with_name("ronde"))}


@pytest.fixture
def hub() -> str:
    """A fresh loopback endpoint for one test's zenoh network."""
    return f"tcp/127.0.0.1:{free_port()}"


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None) -> Iterator[None]:
    """Run a test not marked `processes`, its fixtures' setup and teardown included, with
    Python and `ronde` refused as programs to start."""
    if item.get_closest_marker("processes") is not None:
        return (yield)
    start = subprocess.Popen._execute_child

    def refuse(self: subprocess.Popen, args: object, *rest: object) -> None:
        program = str(args[0] if isinstance(args, list | tuple) else args)
        if program in PROGRAMS:
            raise RuntimeError(f"{item.nodeid} starts {program}: mark it processes")
        start(self, args, *rest)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(subprocess.Popen, "_execute_child", refuse)
        return (yield)
