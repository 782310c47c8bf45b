"""Shared fixtures: the installed `ronde` command and loopback zenoh endpoints."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from ronde.launch import free_port

RONDE = [sys.executable, "-m", "ronde"]
DATA = Path(__file__).parent / "data"


def run_ronde(*args: str, timeout: float = 60.0) -> subprocess.CompletedProcess[str]:
    """Run `ronde ARGS` as a user would, capturing its output."""
    return subprocess.run(
        [*RONDE, *args], capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL
    )


@pytest.fixture
def hub() -> str:
    """A fresh loopback endpoint for one test's zenoh network."""
    return f"tcp/127.0.0.1:{free_port()}"
