"""`ronde watch`, `record`, `replay` and `report` against a real `ronde run` and against
garbage from a plain zenoh session; a recorder killed; the run's hub endpoint taken."""

from __future__ import annotations

import json
import signal
import socket
import subprocess
import time
from pathlib import Path
from typing import Any

import pytest
import zenoh
from mcap.exceptions import EndOfFile
from mcap.reader import make_reader
from mcap.records import Message
from mcap.stream_reader import StreamReader

from ronde.recording import read_recording

from helpers import DATA, run_ronde, start_ronde

pytestmark = pytest.mark.processes

MISSION = DATA / "missions" / "corridor.mission"
WORLD = DATA / "world" / "corridor.yaml"
UNMEASURED = ("wall_s", "real_time_factor", "exits", "nodes", "clock")  # the run process knew


def _plain_hub(endpoint: str) -> zenoh.Session:
    """A zenoh session that imports nothing of ronde, listening on `endpoint`."""
    config = zenoh.Config.from_json5(
        json.dumps(
            {
                "mode": "peer",
                "listen": {"endpoints": [endpoint]},
                "scouting": {"multicast": {"enabled": False}},
            }
        )
    )
    return zenoh.open(config)


def _wait_for_subscribers(session: zenoh.Session, key: str, peers: int = 1) -> None:
    """Wait until `peers` sessions have joined this one and one subscribes to `key`, then
    a moment for the others' subscriptions."""
    probe = session.declare_publisher(key)
    deadline = time.monotonic() + 30.0
    while len(list(session.info.peers_zid())) < peers or not probe.matching_status.matching:
        assert time.monotonic() < deadline, f"nobody subscribed to {key}"
        time.sleep(0.05)
    probe.undeclare()
    time.sleep(0.5)


def _stop(process: subprocess.Popen[bytes], sig: int = signal.SIGINT) -> int:
    process.send_signal(sig)
    return process.wait(timeout=20)


def _report(folder: Path) -> dict[str, Any]:
    report = json.loads((folder / "report.json").read_text())
    return {k: v for k, v in report.items() if k not in UNMEASURED}


def _judged(recording: Path, out: Path) -> dict[str, Any]:
    """The report `ronde report` makes of a recording."""
    done = run_ronde("report", recording, "--out", out, timeout=120)
    assert done.returncode == 0, done.stderr
    assert (out / "run.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    return _report(out)


@pytest.mark.timeout(600)
def test_a_run_watched_recorded_replayed_and_judged_again(tmp_path: Path, hub: str) -> None:
    files = {name: (tmp_path / name).open("wb") for name in ("watch", "json", "errors")}
    watch = start_ronde("watch", "--connect", hub, stdout=files["watch"], stderr=files["errors"])
    as_json = start_ronde("watch", "--json", "--connect", hub, stdout=files["json"])
    recording = tmp_path / "record.mcap"
    recorder = start_ronde("record", "--out", recording, "--connect", hub)
    try:
        run_dir = tmp_path / "run"
        args = ["--start", "dock", "--world", WORLD, "--out", run_dir, "--listen", hub]
        done = run_ronde("run", MISSION, *args, timeout=400)
        assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
        assert f"listening on {hub}" in done.stdout
        assert _stop(recorder, signal.SIGTERM) == 0
        # the run is over, the watchers wait on; a replay is the next run they hear
        replayed = run_ronde("replay", run_dir / "run.mcap", "--rate", "20", "--listen", hub)
        assert replayed.returncode == 0, replayed.stderr
        time.sleep(1.0)
        assert watch.poll() is None and as_json.poll() is None
        assert _stop(watch) == 0 and _stop(as_json) == 0
    finally:
        for process in (watch, as_json, recorder):
            if process.poll() is None:
                process.kill()
        for file in files.values():
            file.close()
    recorded = list(read_recording(run_dir / "run.mcap"))

    lines = (tmp_path / "watch").read_text().splitlines()
    assert len(lines) < 200 < len(recorded)  # the high-rate topics folded, not flooded
    text = "\n".join(lines)
    assert text.count("supervisor/plan      plan from dock: 2.2 m") == 2
    assert text.count("sim/events           door d-vision closed") == 2
    assert text.count("intruder i1 enters at (22.00, 8.60)") == 2
    assert text.count("supervisor/events    mission finished") == 2
    assert text.count("sim time went back") == 1  # the replay, told as a new run
    assert any(" tick " in line and "est (" in line and "true (" in line for line in lines)
    assert "Traceback" not in (tmp_path / "errors").read_text()

    heard = [json.loads(line) for line in (tmp_path / "json").read_text().splitlines()]
    assert {tuple(line) for line in heard} == {("key", "time", "payload")}
    assert len(heard) >= len(recorded)  # the replay waited for its subscribers: all of it
    assert {line["key"] for line in heard} == {key for key, _, _ in recorded}

    with recording.open("rb") as stream:  # SIGTERM finished the file: it has its summary
        summary = make_reader(stream).get_summary()
    assert summary is not None and summary.statistics is not None
    # all the run's messages, and those the sim sent or heard after it stopped recording
    assert summary.statistics.message_count == len(list(read_recording(recording)))
    assert summary.statistics.message_count >= len(recorded)
    ran = _report(run_dir)
    assert ran["robots"]["r1"]["contacts"] == {"count": 0, "list": []}  # rebuilt alike below
    assert _judged(run_dir / "run.mcap", tmp_path / "judged-run") == ran
    # run.png, drawn by the run's drawing process, is the picture `ronde report` draws
    assert (run_dir / "run.png").read_bytes() == (tmp_path / "judged-run" / "run.png").read_bytes()
    # the recorder heard the vehicle's last pose too, sent after the sim's end
    live = _judged(recording, tmp_path / "judged-record")
    live_error, run_error = (r["robots"]["r1"].pop("localization") for r in (live, ran))
    assert live_error["rms_m"] == pytest.approx(run_error["rms_m"], rel=0.05)
    assert live == ran


@pytest.mark.timeout(120)
def test_watch_says_what_is_no_ronde_message_in_one_raw_line_and_goes_on(
    tmp_path: Path, hub: str
) -> None:
    garbage = [
        ("ronde/r1/sim/clock", b"\xff\xfe not json"),
        ("ronde/r1/supervisor/events", b'{"t": "soon", "kind": "goal"}'),
        ("ronde/r1/vehicle/pose", b"[]"),
        ("ronde/r1/sim/clock", b""),
        ("ronde/r1/sim/sonar", b"x" * 200_000),
        ("ronde/r9/nobody/knows", b"\x00\x01\x02"),
    ]
    finished = b'{"v": 1, "t": 9.0, "kind": "mission-finished"}'
    with (
        _plain_hub(hub) as session,
        (tmp_path / "watch").open("wb") as shown,
        (tmp_path / "json").open("wb") as told,
    ):
        watch = start_ronde("watch", "--connect", hub, stdout=shown)
        as_json = start_ronde("watch", "--json", "--connect", hub, stdout=told)
        try:
            _wait_for_subscribers(session, "ronde/r1/sim/clock", peers=2)
            # blocking, as ronde's own nodes publish: a dropping put may lose the 200 kB one
            block = zenoh.CongestionControl.BLOCK
            for key, payload in garbage:
                session.put(key, payload, congestion_control=block)
            session.put("ronde/r1/supervisor/events", finished, congestion_control=block)
            time.sleep(1.5)
            assert watch.poll() is None and as_json.poll() is None
            assert _stop(watch) == 0 and _stop(as_json) == 0
        finally:
            for process in (watch, as_json):
                if process.poll() is None:
                    process.kill()
    lines = (tmp_path / "watch").read_text().splitlines()
    heard = [json.loads(line) for line in (tmp_path / "json").read_text().splitlines()]
    raw = [line for line in lines if ", raw: " in line]
    assert len(raw) == len(garbage), lines
    assert "sim/clock            not a Clock message (not JSON), raw: b'\\xff\\xfe" in raw[0]
    assert "not a SupervisorEvent message (SupervisorEvent: Expected `float`" in raw[1]
    assert "nobody/knows         not JSON, raw: b'\\x00\\x01\\x02'" in raw[-1]
    assert all(len(line) < 300 for line in lines)
    assert lines[-1].endswith("supervisor/events    mission finished")
    assert [line["key"] for line in heard] == [key for key, _ in garbage] + [
        "ronde/r1/supervisor/events"
    ]
    assert [line.get("error") is not None for line in heard] == [True] * len(garbage) + [False]


@pytest.mark.timeout(120)
def test_a_recorder_killed_leaves_its_file_readable_to_its_last_second(
    tmp_path: Path, hub: str
) -> None:
    path = tmp_path / "killed.mcap"
    sent: list[float] = []  # wall time of each clock put
    with _plain_hub(hub) as session:
        recorder = start_ronde("record", "--out", path, "--connect", hub)
        try:
            _wait_for_subscribers(session, "ronde/r1/sim/clock")
            for tick in range(200):  # 4 s
                payload = json.dumps({"v": 1, "t": tick * 0.08, "tick": tick, "dt": 0.08})
                session.put("ronde/r1/sim/clock", payload.encode())
                sent.append(time.monotonic())
                time.sleep(0.02)
            recorder.send_signal(signal.SIGKILL)
            killed = time.monotonic()
            recorder.wait(timeout=10)
        finally:
            if recorder.poll() is None:
                recorder.kill()
    ticks = []
    with path.open("rb") as stream:
        try:
            for record in StreamReader(stream).records:
                if isinstance(record, Message):
                    ticks.append(json.loads(record.data)["tick"])
        except EndOfFile:  # no summary: the recorder never finished the file
            pass
    # flushed every second; two seconds allowed for the flush's own loop under load
    before = sum(1 for at in sent if at < killed - 2.0)
    assert before > 50
    assert ticks[:before] == list(range(before))


def test_a_run_refuses_a_hub_endpoint_in_use_before_any_node_links_to_it(tmp_path: Path) -> None:
    with socket.socket() as holder:
        holder.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)  # past TIME_WAIT links
        for _ in range(300):  # the README's hub, once another run that holds it has let go
            try:
                holder.bind(("127.0.0.1", 7447))
                break
            except OSError:
                time.sleep(0.1)
        holder.listen()
        done = run_ronde("run", MISSION, "--start", "dock", "--out", tmp_path)
        holder.setblocking(False)
        with pytest.raises(BlockingIOError):  # refused before any node linked to the holder
            holder.accept()
    assert done.returncode == 2
    assert "cannot listen on tcp/127.0.0.1:7447: the address is in use" in done.stderr
    assert "choose another with --listen ENDPOINT" in done.stderr
    assert "Traceback" not in done.stderr


def test_bad_recordings_rates_and_key_expressions_exit_2_naming_them(tmp_path: Path) -> None:
    unrun = tmp_path / "unrun.mcap"
    from ronde.recording import Recording

    with Recording(unrun) as recording:
        recording.add("ronde/r1/sim/clock", b'{"v": 1, "t": 0.0, "tick": 0, "dt": 0.08}', 0.0)
    (tmp_path / "notes.txt").write_text("hello")
    for args, said in (
        (["report", unrun], "carries no run.json"),
        (["report", tmp_path / "notes.txt"], "notes.txt: not an MCAP file"),
        (["replay", tmp_path / "gone.mcap"], "gone.mcap: cannot read: No such file"),
        (["replay", unrun, "--rate", "-2"], "--rate: '-2', expected a positive factor, 0 or max"),
        (["watch", "ronde//x"], "key expression 'ronde//x': Invalid Key Expr"),
        (["record", "a/**/**", "--out", unrun], "key expression 'a/**/**'"),
    ):
        done = run_ronde(*args)
        assert done.returncode == 2, (args, done.stderr)
        assert said in done.stderr, (args, done.stderr)
        assert "Traceback" not in done.stderr
