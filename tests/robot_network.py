"""The simulated robot as separate processes on a loopback zenoh network, for tests."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from ronde.bus import peer_options
from ronde.driver import Drive, ScriptDriver
from ronde.launch import Launch

ARENA = Path(__file__).parent / "data" / "robot" / "arena.yaml"


@contextmanager
def robot_processes(
    seed: int = 0, robot: str = "r1", record: Path | None = None
) -> Iterator[Launch]:
    """`ronde sim` (in the arena, at its centre) and `ronde vehicle`, on a fresh port; the
    sim records the robot's traffic into `record` when given."""
    with Launch() as launch:
        sim = ["sim", "--places", str(ARENA), "--start", "centre", "--seed", str(seed)]
        if record is not None:
            sim += ["--record", str(record)]
        launch.start("sim", [*sim, "--robot", robot], hub=True)
        launch.start("vehicle", ["vehicle", "--robot", robot])
        yield launch


def drive(launch: Launch, *script: str, robot: str = "r1") -> Drive:
    """Run a script in lockstep against the launched robot."""
    return ScriptDriver(peer_options(connect=(launch.hub,)), robot).run(list(script))
