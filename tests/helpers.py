"""What several tests share: the test data, `ronde` run as a user runs it, the simulated
robot as processes on a loopback zenoh network, a line of sight nothing blocks, and which
robots the `calibrations` fixture measures."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from ronde.bus import peer_options
from ronde.driver import Drive, ScriptDriver
from ronde.launch import Launch

TESTS = Path(__file__).parent
DATA = TESTS / "data"
SCENARIOS = TESTS / "scenarios"
EXAMPLES = TESTS.parent / "examples"
ARENA = DATA / "robot" / "arena.yaml"
CALIBRATED = range(10)  # the robots (sim seeds) that the `calibrations` fixture measures
RONDE = [str(Path(sys.executable).with_name("ronde"))]  # the installed command


def run_ronde(
    *args: str | Path, timeout: float = 60.0, columns: int | None = None
) -> subprocess.CompletedProcess[str]:
    """Run `ronde ARGS` as a user would, capturing its output (on a terminal `columns` wide,
    when given, so that tables do not wrap)."""
    env = None if columns is None else {**os.environ, "COLUMNS": str(columns)}
    return subprocess.run(
        [*RONDE, *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout,
        stdin=subprocess.DEVNULL,
        env=env,
    )


def start_ronde(*args: str | Path, **popen: Any) -> subprocess.Popen[bytes]:
    """Start `ronde ARGS` as a process of its own, its stdin closed."""
    return subprocess.Popen([*RONDE, *map(str, args)], stdin=subprocess.DEVNULL, **popen)


@contextmanager
def robot_processes(
    seed: int = 0, robot: str = "r1", record: Path | None = None
) -> Iterator[Launch]:
    """`ronde sim` (in the arena, at its centre) and a stand-alone `ronde vehicle` speaking
    encoders and motors with it, on a fresh port; the sim records the robot's traffic into
    `record` when given."""
    with Launch() as launch:
        sim = ["sim", "--places", str(ARENA), "--start", "centre", "--seed", str(seed)]
        sim += ["--vehicle", "external"]
        if record is not None:
            sim += ["--record", str(record)]
        launch.start("sim", [*sim, "--robot", robot], hub=True)
        launch.start("vehicle", ["vehicle", "--robot", robot])
        yield launch


def drive(launch: Launch, *script: str, robot: str = "r1") -> Drive:
    """Run a script in lockstep against the launched robot."""
    return ScriptDriver(peer_options(connect=(launch.hub,)), robot).run(list(script))


def always_clear(p: object, q: object) -> bool:
    """A line of sight between any two points: nothing blocks it."""
    return True


def certificates(folder: Path) -> tuple[Path, Path, Path]:
    """A certificate authority, and a certificate it signed for 127.0.0.1 and its key, made
    by openssl in `folder`: (ca.pem, cert.pem, key.pem)."""

    def openssl(*args: str) -> None:
        subprocess.run(["openssl", *args], cwd=folder, check=True, capture_output=True)

    new = ("-newkey", "rsa:2048", "-nodes", "-days", "2")
    openssl("req", "-x509", *new, "-keyout", "ca.key", "-out", "ca.pem", "-subj", "/CN=ronde CA")
    openssl("req", *new[:3], "-keyout", "key.pem", "-out", "cert.csr", "-subj", "/CN=ronde")
    (folder / "san.cnf").write_text("subjectAltName=IP:127.0.0.1\n")
    signed = ("-CA", "ca.pem", "-CAkey", "ca.key", "-CAcreateserial", "-extfile", "san.cnf")
    openssl("x509", "-req", "-in", "cert.csr", *signed, "-out", "cert.pem", "-days", "2")
    return folder / "ca.pem", folder / "cert.pem", folder / "key.pem"
