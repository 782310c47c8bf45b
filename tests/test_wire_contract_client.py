"""The wire contract is enough: examples/zenoh_client.py, which does not import ronde,
drives the simulated robot and has its malformed commands refused. The vehicle is
calibrated for the robot it drives (each seed's wheels have their own errors), so the
turn it is told is the turn the robot makes."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from helpers import ARENA, EXAMPLES, run_ronde, start_ronde

pytestmark = pytest.mark.processes


@pytest.mark.parametrize("hosting", ["hosted", "external"])
def test_a_plain_zenoh_client_drives_the_simulated_robot(
    hub: str, tmp_path: Path, hosting: str
) -> None:
    """Hosted: the sim's own vehicle controller, paced (nothing steps it); external: a
    stand-alone `ronde vehicle` over encoders and motors."""
    calibration = tmp_path / "calibration.yaml"
    assert run_ronde("calibrate", "--seed", "11", "--out", calibration).returncode == 0
    sim = ("sim", "--places", ARENA, "--start", "centre", "--seed", "11", "--listen", hub)
    if hosting == "hosted":
        nodes = [start_ronde(*sim, "--realtime", "4", "--calibration", calibration)]
    else:
        nodes = [
            start_ronde(*sim, "--vehicle", "external"),
            start_ronde("vehicle", "--calibration", calibration, "--connect", hub),
        ]
    try:
        client = subprocess.run(
            [sys.executable, str(EXAMPLES / "zenoh_client.py"), hub],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert client.returncode == 0, client.stderr
        results = json.loads(client.stdout)
        for node in nodes:
            node.send_signal(signal.SIGTERM)
        for node in nodes:
            node.wait(timeout=2.0)
    finally:
        for node in nodes:
            node.kill()
            node.wait()
    assert results["ronde_imported"] is False
    assert results["move_reply"]["ok"] is True
    assert results["moved"] == pytest.approx(2.0, abs=0.02)
    assert results["turn_reply"]["ok"] is True
    assert results["turned_deg"] == pytest.approx(90.0, abs=1.0)
    assert len(results["garbage"]) == 10
    assert all(reply["ok"] is False and reply["error"] for reply in results["garbage"])
    assert results["settings_kept"] is True
    assert results["pose_kept"] is True
    assert [node.returncode for node in nodes] == [0] * len(nodes)
