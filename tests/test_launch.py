"""Forked nodes: their output goes to their log, their exit code to the parent, they end
with their parent, and nothing forks once a zenoh session is open."""

from __future__ import annotations

import functools
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from ronde.bus import Opened
from ronde.launch import Launch, free_port, in_child

pytestmark = pytest.mark.processes  # forked and spawned children, Python started


def _python(script: str, timeout: float = 30.0) -> subprocess.CompletedProcess[str]:
    """Run a script in a fresh interpreter (this one may have opened zenoh sessions)."""
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(script)],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def test_a_forked_node_logs_its_output_and_its_exit_code(tmp_path: Path) -> None:
    done = _python(
        f"""
        import sys
        from pathlib import Path
        from ronde.launch import Launch

        def fails():
            raise ValueError("no such wall")

        with Launch(log_dir=Path({str(tmp_path)!r})) as launch:
            launch.fork("fine", lambda: print("hello from a node"))
            launch.fork("fails", fails)
            launch.fork("exits", lambda: sys.exit(3))
            while len(launch.failed()) < 3:
                pass
            print(sorted(launch.failed().items()), sorted(launch.usage()))
        """
    )
    assert done.returncode == 0, done.stderr
    assert "[('exits', 3), ('fails', 1), ('fine', 0)] ['exits', 'fails', 'fine']" in done.stdout
    assert (tmp_path / "fine.log").read_text() == "hello from a node\n"
    failed = (tmp_path / "fails.log").read_text()
    assert "Traceback" in failed and "ValueError: no such wall" in failed


def test_a_forked_node_ends_with_its_parent(tmp_path: Path) -> None:
    pid_file = tmp_path / "child.pid"
    parent = subprocess.Popen(
        [
            sys.executable,
            "-c",
            textwrap.dedent(
                f"""
                import os, time
                from pathlib import Path
                from ronde.launch import Launch

                def node():
                    Path({str(pid_file)!r}).write_text(str(os.getpid()))
                    time.sleep(60)

                Launch().fork("sleeper", node)
                time.sleep(60)
                """
            ),
        ]
    )
    try:
        for _ in range(200):
            if pid_file.exists() and pid_file.read_text():
                break
            time.sleep(0.05)
        child = int(pid_file.read_text())
        parent.kill()
        parent.wait(timeout=5)
        for _ in range(100):
            if not Path(f"/proc/{child}").exists():
                break
            time.sleep(0.05)
        assert not Path(f"/proc/{child}").exists()
    finally:
        parent.kill()
        parent.wait()


def test_work_in_a_child_brings_its_json_back() -> None:
    done = _python(
        """
        import sys
        from ronde.launch import in_child

        print(in_child(lambda: {"verdicts": [1, 2]}), in_child(lambda: sys.exit(2)))
        """
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "(0, {'verdicts': [1, 2]}) (2, None)"


def test_nothing_forks_once_a_zenoh_session_was_opened(monkeypatch: pytest.MonkeyPatch) -> None:
    """A node is not forked then; work for a child is done by a spawned interpreter."""
    monkeypatch.setattr(Opened, "session", True)
    with pytest.raises(RuntimeError, match="after a zenoh session"):
        Launch().fork("late", lambda: None)
    assert in_child(functools.partial(max, [3, 9, 4])) == (0, 9)
    assert in_child(functools.partial(sys.exit, 3)) == (3, None)


def test_a_spawned_node_runs_pickled_work_and_a_retired_one_is_killed_aside(
    tmp_path: Path,
) -> None:
    with Launch(log_dir=tmp_path) as launch:
        launch.spawn("greets", functools.partial(print, "hello from a spawned node"))
        launch.spawn("waits", functools.partial(time.sleep, 60), log="waits.restart-1")
        deadline = time.monotonic() + 30
        while "greets" not in launch.failed() and time.monotonic() < deadline:
            time.sleep(0.05)
        assert launch.failed() == {"greets": 0}
        launch.retire("waits")  # killed and reaped, not a node that failed
        assert launch.failed() == {"greets": 0}
        ((name, process),) = launch.retired
        assert (name, process.returncode) == ("waits", -9)
    assert (tmp_path / "greets.log").read_text() == "hello from a spawned node\n"
    assert (tmp_path / "waits.restart-1.log").exists()


def test_a_free_port_is_never_handed_out_twice_by_one_process() -> None:
    """A run picks its hub's port and its sim's before either listens: the system, asked
    again, gives the ports it just freed (one run's sim was given its hub's port)."""
    ports = [free_port() for _ in range(3000)]
    assert len(set(ports)) == len(ports)
