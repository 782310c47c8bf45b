"""The nodes started by hand, as the README shows them: the sim waits for the members it is
told to expect, each node says when it joins and leaves, and the mission's end ends the
sim's clock, after which every node leaves on its own."""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest

from ronde.demo import DEMO_MISSION, DEMO_WORLD
from ronde.perception.node import LAG

from helpers import start_ronde

pytestmark = pytest.mark.processes


@pytest.mark.timeout(300)
def test_the_readme_nodes_fly_the_night_round_and_leave_when_it_ends(
    hub: str, tmp_path: Path
) -> None:
    logs = {name: (tmp_path / f"{name}.log").open("wb") for name in ("sim", "perc", "sup")}
    sim_args = ["--start", "dock", "--world", DEMO_WORLD, "--listen", hub]
    sim_args += ["--expect", "perception", "--expect", "supervisor"]
    nodes = {
        "sim": start_ronde("sim", *sim_args, stderr=logs["sim"]),
        "perc": start_ronde("perception", "--connect", hub, stderr=logs["perc"]),
        "sup": start_ronde(
            "supervisor", "--mission", DEMO_MISSION, "--start", "dock", "--connect", hub,
            stderr=logs["sup"],
        ),
    }  # fmt: skip
    try:
        codes = {name: process.wait(timeout=240) for name, process in nodes.items()}
    finally:
        for process in nodes.values():
            if process.poll() is None:
                process.kill()
                process.wait()
        for log in logs.values():
            log.close()
    text = {name: (tmp_path / f"{name}.log").read_text() for name in nodes}
    assert codes == {"sim": 0, "perc": 0, "sup": 0}, text
    lines = {name: log.splitlines() for name, log in text.items()}
    assert lines["sim"][:-1] == [
        "sim: r1's clock started; lockstep members: perception, supervisor",
        "sim: clock ended at 480.16 s: every mission finished",
    ]
    sim = _counted(lines["sim"][-1], "sim")
    for name, node in (("perc", "perception"), ("sup", "supervisor")):
        assert lines[name][:-1] == [
            f"{node} (r1): joined the sim's lockstep",
            f"{node} (r1): left: the sim's clock ended",
        ]
        member = _counted(lines[name][-1], node)
        batch, ack = f"ronde/r1/sim/batch/{node}", f"ronde/r1/sim/ack/{node}"
        assert member["received"][batch] == sim["sent"][batch] > 1000  # every batch came
        assert member["sent"][ack] == member["received"][batch]  # each answered once
        late = LAG if node == "perception" else 1  # the answers to its last batches, after
        assert 0 <= member["sent"][ack] - sim["received"][ack] <= late  # the end


def _counted(line: str, node: str) -> dict[str, dict[str, int]]:
    """What a node's last line says it counted."""
    said = f"{node} (r1): counted "
    assert line.startswith(said), line
    return json.loads(line.removeprefix(said))


def test_a_node_stopped_by_a_signal_says_it_left(hub: str) -> None:
    sim = start_ronde("sim", "--listen", hub, stderr=subprocess.PIPE)
    perception = start_ronde("perception", "--connect", hub, stderr=subprocess.PIPE)
    try:
        assert perception.stderr is not None
        assert perception.stderr.readline() == b"perception (r1): joined the sim's lockstep\n"
        perception.terminate()
        assert perception.wait(timeout=10) == 0
        left, counted = perception.stderr.read().decode().splitlines()
        assert left == "perception (r1): left the sim's lockstep"
        # a sim with no --expect waits for no member: its clock may have started already
        member = _counted(counted, "perception")
        batches = member["received"].get("ronde/r1/sim/batch/perception", 0)
        answered = member["sent"].get("ronde/r1/sim/ack/perception", 0)
        assert 0 <= batches - answered <= LAG  # each answered, but those that came as it
        # stopped: its lag lets the sim send it one batch more than it has answered
    finally:
        for process in (perception, sim):
            if process.poll() is None:
                process.terminate()
            process.wait(timeout=10)
