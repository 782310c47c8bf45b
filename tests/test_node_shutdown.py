"""Node processes exit promptly on SIGTERM or SIGINT, their zenoh sessions closed."""

from __future__ import annotations

import signal
import subprocess
import time

import pytest

from ronde.bus import peer_options
from ronde.node import Node

from helpers import ARENA, start_ronde

pytestmark = pytest.mark.processes


def _answers(hub: str, key: str) -> bool:
    """Whether something answers queries on `key` within a few seconds."""
    with Node("probe", "r1", peer_options(connect=(hub,))) as node:
        for _ in range(50):
            if node.get(key, b"GetEstSpeed", timeout=0.25):
                return True
            time.sleep(0.1)
    return False


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_vehicle_exits_within_a_second_of_a_signal(hub: str, sig: signal.Signals) -> None:
    sim = start_ronde(
        *("sim", "--places", str(ARENA), "--start", "centre", "--vehicle", "external"),
        *("--listen", hub),
        stderr=subprocess.PIPE,
    )
    vehicle = start_ronde("vehicle", "--connect", hub, stderr=subprocess.PIPE)
    try:
        assert _answers(hub, "ronde/r1/vehicle/cmd")
        vehicle.send_signal(sig)
        vehicle.wait(timeout=1.0)
        sim.send_signal(sig)
        sim.wait(timeout=1.0)
    finally:
        for process in (sim, vehicle):
            process.kill()
            process.wait()
    assert vehicle.returncode == 0
    assert sim.returncode == 0


def test_vehicle_alone_exits_on_sigterm_while_waiting_for_the_sim(hub: str) -> None:
    vehicle = start_ronde("vehicle", "--connect", hub, stderr=subprocess.PIPE)
    try:
        time.sleep(1.5)  # let it open its session and start asking for the sim
        assert vehicle.poll() is None
        vehicle.send_signal(signal.SIGTERM)
        vehicle.wait(timeout=1.0)
    finally:
        vehicle.kill()
        vehicle.wait()
    assert vehicle.returncode == 0
