"""The robot's side and the supervisor on two hosts: the sim (hosting the vehicle
controller) and perception in one network namespace, the supervisor in another, joined by
zenoh over TCP across a veth link; the night round is flown and judged again from the
sim's recording alone.

Network namespaces need root and iproute2 (`ip netns`): where the machine does not allow
them, the test says so and skips.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest

from ronde import wire
from ronde.demo import DEMO_BUILDING, DEMO_MISSION, DEMO_WORLD

from helpers import RONDE

pytestmark = pytest.mark.processes

ROBOT_IP, STATION_IP = "10.231.0.1", "10.231.0.2"
HUB = f"tcp/{ROBOT_IP}:7447"  # the robot's sim listens on its side of the link


def _ip(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(["ip", *args], capture_output=True, text=True, timeout=10)


@pytest.fixture
def hosts() -> Iterator[tuple[str, str]]:
    """Two namespaces, `robot` and `station`, each with its loopback up, linked by veth."""
    if shutil.which("ip") is None:
        pytest.skip("iproute2's `ip` is not installed: no network namespaces")
    tag = str(os.getpid())
    robot, station = f"ronde-robot-{tag}", f"ronde-station-{tag}"
    made = _ip("netns", "add", robot)
    if made.returncode != 0:
        pytest.skip(f"this machine does not allow network namespaces: {made.stderr.strip()}")
    try:
        steps = [
            ("netns", "add", station),
            ("link", "add", f"rr{tag}", "type", "veth", "peer", "name", f"rs{tag}"),
            ("link", "set", f"rr{tag}", "netns", robot),
            ("link", "set", f"rs{tag}", "netns", station),
            ("-n", robot, "addr", "add", f"{ROBOT_IP}/24", "dev", f"rr{tag}"),
            ("-n", station, "addr", "add", f"{STATION_IP}/24", "dev", f"rs{tag}"),
            ("-n", robot, "link", "set", f"rr{tag}", "up"),
            ("-n", station, "link", "set", f"rs{tag}", "up"),
            ("-n", robot, "link", "set", "lo", "up"),
            ("-n", station, "link", "set", "lo", "up"),
        ]
        for step in steps:
            done = _ip(*step)
            if done.returncode != 0:
                pytest.skip(f"cannot link two namespaces (ip {' '.join(step)}): {done.stderr}")
        yield robot, station
    finally:
        _ip("netns", "del", robot)
        _ip("netns", "del", station)  # its end of the veth pair goes with it


def _on(host: str, *args: str | Path, log: Path, cwd: Path) -> subprocess.Popen[bytes]:
    """`ronde ARGS` on `host`; `ip netns exec` execs it, so the pid is the node's."""
    with log.open("wb") as out:
        return subprocess.Popen(
            ["ip", "netns", "exec", host, *RONDE, *map(str, args)],
            stdin=subprocess.DEVNULL,
            stdout=out,
            stderr=subprocess.STDOUT,
            cwd=cwd,
        )


@pytest.mark.timeout(300)
def test_the_supervisor_on_another_host_flies_the_night_round(
    hosts: tuple[str, str], tmp_path: Path
) -> None:
    robot, station = hosts
    mission = wire.RunInput(file=str(DEMO_MISSION), text=DEMO_MISSION.read_text())
    description = wire.RunDescription(
        places=wire.RunInput(file=str(DEMO_BUILDING), text=DEMO_BUILDING.read_text()),
        seed=0,
        world=wire.RunInput(file=str(DEMO_WORLD), text=DEMO_WORLD.read_text()),
        robots=[wire.RunRobot(name="r1", start="dock", mission=mission)],
    )
    (tmp_path / "run.json").write_bytes(wire.encode(description))
    sim_args = ["--start", "dock", "--world", DEMO_WORLD, "--listen", HUB]
    sim_args += ["--expect", "perception", "--expect", "supervisor"]
    sim_args += ["--record", "run.mcap", "--attach", "run.json"]
    nodes = {
        "sim": _on(robot, "sim", *sim_args, log=tmp_path / "sim.log", cwd=tmp_path),
        "perception": _on(
            robot, "perception", "--connect", HUB, log=tmp_path / "perception.log", cwd=tmp_path
        ),
        "supervisor": _on(
            station,
            "supervisor",
            "--mission",
            DEMO_MISSION,
            "--start",
            "dock",
            "--connect",
            HUB,
            "--listen",
            f"tcp/{STATION_IP}:0",
            log=tmp_path / "supervisor.log",
            cwd=tmp_path,
        ),
    }
    try:
        assert nodes["sim"].wait(timeout=240) == 0, (tmp_path / "sim.log").read_text()
    finally:
        for process in nodes.values():
            if process.poll() is None:
                process.terminate()
        for process in nodes.values():
            try:
                process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
    for name in nodes:
        assert "Traceback" not in (tmp_path / f"{name}.log").read_text(), name

    judged = subprocess.run(
        [*RONDE, "report", tmp_path / "run.mcap", "--out", tmp_path / "report"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert judged.returncode == 0, judged.stdout + judged.stderr
    report = json.loads((tmp_path / "report" / "report.json").read_text())
    tasks = report["robots"]["r1"]["tasks"]
    assert [t["success"] for t in tasks] == [True, True, True], tasks
