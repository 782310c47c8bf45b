"""`ronde send` and `ronde sim --realtime` through real processes, and their refusals."""

from __future__ import annotations

import contextlib
import json
import subprocess
import time
from collections.abc import Iterator

import pytest

from ronde import wire
from ronde.bus import open_session, peer_options

from helpers import ARENA, run_ronde, start_ronde

pytestmark = pytest.mark.processes


def _send(hub: str, command: str) -> subprocess.CompletedProcess[str]:
    return run_ronde("send", command, "--connect", hub, "--timeout", "2")


HOSTINGS = {
    "hosted": (["--realtime", "2"], []),  # the sim's own controller; paced, as nothing steps it
    "external": (["--vehicle", "external"], [["vehicle"]]),  # a stand-alone `ronde vehicle`
}


@contextlib.contextmanager
def robot(hub: str, hosting: str, link: tuple[str, ...] = ()) -> Iterator[None]:
    """A sim on `hub` (listening there, or linked as `link` says) with its vehicle hosted as
    `hosting` says, stopped at the end."""
    sim_args, others = HOSTINGS[hosting]
    processes = [
        start_ronde(
            "sim", "--places", ARENA, "--start", "centre", *sim_args, *(link or ("--listen", hub))
        )
    ]
    processes += [start_ronde(*args, "--connect", hub) for args in others]
    try:
        yield
    finally:
        for process in processes:
            process.terminate()
            process.wait(timeout=5)


@pytest.mark.parametrize("hosting", list(HOSTINGS))
def test_send_prints_the_reply_and_exits_2_when_refused(hub: str, hosting: str) -> None:
    with robot(hub, hosting):
        for _ in range(50):
            done = _send(hub, "GetEstSpeed")
            if done.returncode == 0:
                break
            time.sleep(0.2)
        assert done.returncode == 0, done.stderr
        assert done.stderr == ""  # a one-shot command does not say what it counted
        reply = json.loads(done.stdout)
        assert reply["ok"] is True and reply["command"] == "GetEstSpeed"
        moved = json.loads(_send(hub, "m 0.5, 0.2").stdout)
        assert moved == {
            "v": 1,
            "ok": True,
            "command": "move",
            "d": 0.5,
            "speed": 0.2,
            "accel": 0.3,
        }
        refused = _send(hub, "m fast")
        assert refused.returncode == 2
        assert json.loads(refused.stdout)["ok"] is False


@pytest.mark.parametrize("hosting", list(HOSTINGS))
def test_a_vehicle_whose_supervisor_falls_silent_stops_and_says_so(hub: str, hosting: str) -> None:
    said: list[wire.VehicleEvent] = []
    # The test's session is the hub and subscribes first: the vehicle links to it as it
    # starts, so no event it says goes out before it knows of the subscriber (a session
    # linked later, through gossip, could miss them all).
    link = ("--connect", hub, "--listen", "tcp/127.0.0.1:0")
    with open_session(peer_options(listen=(hub,))) as session, robot(hub, hosting, link):
        session.declare_subscriber(
            "ronde/r1/vehicle/events",
            lambda sample: said.append(wire.decode(sample.payload.to_bytes(), wire.VehicleEvent)),
        )
        for _ in range(50):
            if _send(hub, "alive").returncode == 0:  # a supervisor, once
                break
            time.sleep(0.2)
        assert json.loads(_send(hub, "m 5, 0.2").stdout)["ok"] is True
        deadline = time.monotonic() + 20
        while not any(e.kind == "stopped" for e in said) and time.monotonic() < deadline:
            time.sleep(0.1)
    stopped = next(e for e in said if e.kind == "stopped")
    assert stopped.detail["reason"] == "no command or heartbeat from a supervisor for 1 s"
    assert stopped.t >= stopped.detail["heard"] + 1.0 - 1e-6


def test_send_without_a_vehicle_says_so(hub: str) -> None:
    done = run_ronde("send", "GetEstPos", "--connect", hub, "--timeout", "0.5")
    assert done.returncode == 2
    assert "no vehicle answered on ronde/r1/vehicle/cmd" in done.stderr
    assert "Traceback" not in done.stderr


def test_realtime_paces_the_clock_on_the_wall(hub: str) -> None:
    start = time.monotonic()
    done = run_ronde(
        "sim",
        "--places",
        str(ARENA),
        "--start",
        "centre",
        "--listen",
        hub,
        "--expect",
        "",
        "--realtime",
        "4",
        "--duration",
        "4",
    )
    wall = time.monotonic() - start
    assert done.returncode == 0, done.stderr
    assert wall >= 1.0  # 4 sim s at 4x take at least a wall second (start-up on top)


def test_bad_options_are_refused_without_a_traceback(hub: str) -> None:
    for args in (
        ["sim", "--places", str(ARENA), "--start", "centre", "--realtime", "-1"],
        ["sim", "--places", str(ARENA), "--start", "nowhere"],
        ["vehicle", "--robot", "r/1"],
        ["send", "m 1", "--robot", "bad robot"],
    ):
        done = run_ronde(*args, timeout=30)
        assert done.returncode == 2, (args, done.stderr)
        assert "Traceback" not in done.stderr, args


def test_drive_says_where_the_robot_hit_a_wall() -> None:
    done = run_ronde(
        "drive", "--places", str(ARENA), "--start", "centre", "--script", "m 12, 0.5", timeout=120
    )
    assert done.returncode == 2
    assert "'m 12, 0.5' did not finish in 120 sim s: the robot hit wall at (19.9" in done.stderr
    assert "Traceback" not in done.stderr
