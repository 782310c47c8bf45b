"""`ronde run --secure` and real clients: the viewer watches and is refused commands, the
operator sends and asks the mission, no or wrong credentials get no session; the run
flies its mission as an open one does, its Foxglove node hears it as a viewer, and over
mutual TLS a client without the certificates gets no session."""

from __future__ import annotations

import json
import shutil
import signal
import socket
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from ronde.launch import free_port

from foxglove_client import Heard, listen
from helpers import DATA, certificates, run_ronde, start_ronde

pytestmark = pytest.mark.processes

MISSION = DATA / "missions" / "corridor.mission"
PACE = "0.5"  # times real time: the 22 s mission lasts long enough for every client


def _wait_for(path: Path, endpoint: str, timeout: float = 60.0) -> None:
    """Wait until `path` is written and something listens on `endpoint`."""
    host, port = endpoint.split("/", 1)[1].rsplit(":", 1)
    deadline = time.monotonic() + timeout
    while True:
        assert time.monotonic() < deadline, f"no secure run on {endpoint}"
        if path.exists():
            try:
                socket.create_connection((host, int(port)), timeout=1.0).close()
                return
            except OSError:
                pass
        time.sleep(0.1)


@pytest.mark.timeout(300)
def test_a_secure_run_lets_the_operator_command_and_the_viewer_watch_alone(
    tmp_path: Path, hub: str
) -> None:
    out = tmp_path / "flown"
    secure = out / "secure"
    logs = {name: (tmp_path / name).open("wb") for name in ("run", "watch", "watch-errors")}
    args = ["--start", "dock", "--secure", "--listen", hub, "--out", out, "--realtime", PACE]
    flying = start_ronde("run", MISSION, *args, stdout=logs["run"], stderr=logs["run"])
    watch = None
    try:
        _wait_for(secure / "viewer.json5", hub)
        viewer, operator = (
            ("--zenoh-config", secure / "viewer.json5"),
            (
                "--zenoh-config",
                secure / "operator.json5",
            ),
        )
        watch = start_ronde(
            "watch", "--json", *viewer, stdout=logs["watch"], stderr=logs["watch-errors"]
        )
        wrong = tmp_path / "wrong.json5"
        config = json.loads((secure / "operator.json5").read_text())
        config["transport"]["auth"]["usrpwd"]["password"] = "guessed"
        wrong.write_text(json.dumps(config))
        asked = {
            "viewer send": ("send", "GetEstPos", *viewer),
            "viewer mission": ("mission", "status", *viewer),
            "operator send": ("send", "GetEstPos", *operator),
            "operator mission": ("mission", "status", *operator),
            "no credentials": ("send", "GetEstPos", "--connect", hub),
            "wrong password": ("mission", "status", "--zenoh-config", wrong),
            "wrong password watch": ("watch", "--zenoh-config", wrong),
        }
        with ThreadPoolExecutor(len(asked)) as pool:
            futures = {
                name: pool.submit(run_ronde, *call, timeout=60) for name, call in asked.items()
            }
            done = {name: future.result() for name, future in futures.items()}
        assert flying.wait(timeout=200) == 0, (tmp_path / "run").read_text()[-3000:]
        watch.send_signal(signal.SIGINT)
        assert watch.wait(timeout=20) == 0
    finally:
        for process in (flying, watch):
            if process is not None and process.poll() is None:
                process.kill()
        for log in logs.values():
            log.close()

    for name in ("operator send", "operator mission"):
        assert done[name].returncode == 0, done[name].stderr
        assert json.loads(done[name].stdout)["ok"] is True
    for name, key in (("viewer send", "vehicle/cmd"), ("viewer mission", "supervisor/mission")):
        refused = done[name]
        assert refused.returncode == 2 and "Traceback" not in refused.stderr
        assert f"ronde/r1/{key}" in refused.stderr and "refused" in refused.stderr
        assert "the viewer" in refused.stderr, refused.stderr
    unknown = done["no credentials"]
    assert unknown.returncode == 2 and "Traceback" not in unknown.stderr
    assert f"{hub} refused the session; it asks for credentials" in unknown.stderr
    for name in ("wrong password", "wrong password watch"):
        assert done[name].returncode == 2 and "Traceback" not in done[name].stderr
        assert f"{hub} refused the credentials of --zenoh-config {wrong}" in done[name].stderr

    told = "".join((tmp_path / "run").read_text().split())  # unwrapped, in any place
    assert f"ronde watch --zenoh-config {secure / 'viewer.json5'}".replace(" ", "") in told
    report = json.loads((out / "report.json").read_text())
    assert report["success"] is True
    heard = {json.loads(line)["key"] for line in (tmp_path / "watch").read_text().splitlines()}
    assert {"ronde/r1/sim/clock", "ronde/r1/vehicle/pose", "ronde/r1/supervisor/events"} <= heard
    assert "Traceback" not in (tmp_path / "watch-errors").read_text()


@pytest.mark.timeout(300)
def test_a_secure_run_s_foxglove_node_hears_the_robot_as_a_viewer(tmp_path: Path, hub: str) -> None:
    port = free_port()
    heard: list[Heard] = []
    client = threading.Thread(
        target=lambda: heard.append(listen(f"ws://127.0.0.1:{port}", lambda h: False, 90))
    )
    client.start()
    out = tmp_path / "flown"
    args = ["--start", "dock", "--secure", "--foxglove", str(port), "--listen", hub]
    done = run_ronde("run", MISSION, *args, "--out", out, timeout=200)
    client.join(timeout=30)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    moves = [t for m in heard[0].messages["/tf"] for t in m.transforms if t.child_frame_id == "r1"]
    assert len(moves) > 20  # the robot's pose and truth, heard through the hub
    assert heard[0].messages["/r1/sonar"] and heard[0].messages["/map"]
    assert "Traceback" not in (out / "logs" / "foxglove.log").read_text()


@pytest.mark.skipif(shutil.which("openssl") is None, reason="openssl makes the certificates")
@pytest.mark.timeout(300)
def test_a_secure_run_over_mutual_tls_answers_the_operator_and_no_client_without_it(
    tmp_path: Path,
) -> None:
    ca, cert, key = certificates(tmp_path)
    hub = f"tls/127.0.0.1:{free_port()}"
    out = tmp_path / "flown"
    tls = ["--tls-ca", ca, "--tls-cert", cert, "--tls-key", key]
    args = ["--start", "dock", "--secure", *tls, "--listen", hub, "--out", out, "--realtime", PACE]
    with (tmp_path / "run").open("wb") as log:
        flying = start_ronde("run", MISSION, *args, stdout=log, stderr=log)
        try:
            _wait_for(out / "secure" / "operator.json5", hub)
            operator = out / "secure" / "operator.json5"
            config = json.loads(operator.read_text())
            del config["transport"]["link"]  # its user and password, without the certificates
            untrusted = tmp_path / "untrusted.json5"
            untrusted.write_text(json.dumps(config))
            sent = run_ronde("send", "GetEstPos", "--zenoh-config", operator, timeout=60)
            refused = run_ronde("send", "GetEstPos", "--zenoh-config", untrusted, timeout=60)
            assert flying.wait(timeout=200) == 0, (tmp_path / "run").read_text()[-3000:]
        finally:
            if flying.poll() is None:
                flying.kill()
    assert sent.returncode == 0 and json.loads(sent.stdout)["ok"] is True, sent.stderr
    assert refused.returncode == 2 and "Traceback" not in refused.stderr
    assert f"no zenoh session: {hub} refused" in refused.stderr
