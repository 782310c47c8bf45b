"""`ronde view` end to end in headless Chromium: the page of a live run and then of its
replay loads the building, draws the robot moving, fills the event log, and its pause
button stops sim time (as the page and the bus tell it) until its resume button; its speed
control paces a lockstep run; its requests and the bus's garbage do it no harm."""

from __future__ import annotations

import json
import signal
import socket
import subprocess
import threading
import time
import urllib.error
import urllib.request
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import zenoh

from ronde import wire

from browser import Browser
from helpers import DATA, run_ronde, start_ronde

pytestmark = pytest.mark.processes

# the robot drives 2.25 m at once, and back at about 30 s: it moves after the pace is set
MISSION = "be at corridor-4 during +16s-+22s\nbe at dock during +40s-+44s\n"
WORLD = DATA / "world" / "corridor.yaml"  # an intruder at 2 s, a door closing at 3 s
HELD = 1.0  # times real time: the test holds the run back from its start
SPEED = 2.0  # times real time, then set from the page before the robot leaves
STATUS = wire.SimControl(op="status")
PAGE_T = "Number(document.getElementById('time').dataset.t || -1)"
PACE = "ronde.state && ronde.state.pace"
DRAWN = "ronde.drawn.r1 || null"


def _until(what: str, found: Callable[[], Any], timeout: float = 60.0) -> Any:
    """The first true value `found` gives, asked every 0.1 s."""
    deadline = time.monotonic() + timeout
    while True:
        value = found()
        if value:
            return value
        assert time.monotonic() < deadline, f"never: {what}"
        time.sleep(0.1)


def _url(view: subprocess.Popen[bytes]) -> str:
    assert view.stdout is not None
    line = view.stdout.readline().decode()
    assert line.startswith("view: open http://127.0.0.1:"), line
    return line.split()[-1]


def _post(url: str, body: bytes, kind: str = "application/json") -> tuple[int, dict[str, Any]]:
    request = urllib.request.Request(url, data=body, headers={"Content-Type": kind})
    try:
        with urllib.request.urlopen(request) as answer:
            return answer.status, json.load(answer)
    except urllib.error.HTTPError as error:
        return error.code, json.load(error)


class Clocks:
    """The `sim/clock` samples a plain zenoh session hears on the hub."""

    def __init__(self, hub: str) -> None:
        config = {
            "mode": "peer",
            # the hub is the run's, not up yet: linked as soon as it is
            "connect": {"endpoints": [hub], "retry": {"period_init_ms": 50, "period_max_ms": 200}},
            "scouting": {"multicast": {"enabled": False}},
        }
        self.session = zenoh.open(zenoh.Config.from_json5(json.dumps(config)))
        self.heard: list[float] = []
        self._lock = threading.Lock()
        self.session.declare_subscriber("ronde/r1/sim/clock", self._on_clock)

    def _on_clock(self, sample: zenoh.Sample) -> None:
        with self._lock:
            self.heard.append(json.loads(sample.payload.to_bytes())["t"])

    def since(self, count: int) -> list[float]:
        with self._lock:
            return self.heard[count:]

    def pace(self, control: wire.SimControl = STATUS) -> wire.SimPace:
        """The clock's pace after `control`, asked of sim/control."""
        found = self._ask(control, timeout=2.0)
        assert found, "nothing answered sim/control"
        return found[0]

    def hold_back(self, speed: float, timeout: float = 60.0) -> None:
        """Pace the sim at `speed` as soon as it answers, before its clock has run far (its
        clock waits for its members to start): the page then finds the run where it began."""
        control, deadline = wire.SimControl(op="speed", speed=speed), time.monotonic() + timeout
        while not self._ask(control, timeout=0.2):
            assert time.monotonic() < deadline, "the sim never answered sim/control"
            time.sleep(0.02)

    def _ask(self, control: wire.SimControl, timeout: float) -> list[wire.SimPace]:
        payload = wire.encode(control)
        replies = self.session.get("ronde/r1/sim/control", payload=payload, timeout=timeout)
        return [wire.decode(r.ok.payload.to_bytes(), wire.SimPace) for r in replies if r.ok]


def _moves(page: Browser) -> None:
    """The robot's drawn position changes as the clock goes on."""
    first = _until("the robot drawn", lambda: page.evaluate(DRAWN))
    _until(
        "the robot drawn elsewhere",
        lambda: (lambda now: now and abs(now["x"] - first["x"]) + abs(now["y"] - first["y"]) > 5)(
            page.evaluate(DRAWN)
        ),
    )


def _pause_stops_the_clock(page: Browser, clocks: Clocks, pacing: str) -> None:
    """The pause button stops sim time on the page and on the bus; resume starts it again."""
    page.evaluate("document.getElementById('pause').click()")
    _until("the page paused", lambda: page.evaluate(f"{PACE} && {PACE}.paused"), 10)
    assert "paused" in page.evaluate("document.getElementById('pace').textContent")
    time.sleep(0.5)  # the tick being done when the pause came, and its clock delivered
    paused = clocks.pace()
    assert (paused.paused, paused.pacing) == (True, pacing)
    heard, on_page = len(clocks.heard), page.evaluate(PAGE_T)
    time.sleep(2.0)
    assert clocks.since(heard) == []  # the bus: no tick in 2 s
    assert page.evaluate(PAGE_T) == on_page  # the page: the same time
    assert clocks.pace().t == pytest.approx(paused.t)
    if pacing != "replay":  # a replay's t counts from the recording's first message
        assert on_page == pytest.approx(paused.t)
    page.evaluate("document.getElementById('resume').click()")
    _until("sim time going on", lambda: page.evaluate(PAGE_T) > on_page, 10)
    assert clocks.since(heard)


@pytest.mark.timeout(400)
def test_the_view_shows_a_live_run_and_its_replay_and_pauses_them(tmp_path: Path, hub: str) -> None:
    (tmp_path / "short.mission").write_text(MISSION)
    logs = {name: (tmp_path / f"{name}.log").open("wb") for name in ("view", "run", "replay")}
    view = start_ronde(
        "view", "--connect", hub, "--port", "0", stdout=subprocess.PIPE, stderr=logs["view"]
    )
    processes = [view]
    clocks = Clocks(hub)
    try:
        url = _url(view)
        run_dir = tmp_path / "run"
        run = start_ronde(
            "run", tmp_path / "short.mission", "--start", "dock", "--world", WORLD,
            "--out", run_dir, "--listen", hub, stdout=logs["run"], stderr=subprocess.STDOUT,
        )  # fmt: skip
        processes.append(run)
        clocks.hold_back(HELD)
        with Browser(url, tmp_path) as page:

            def drawn() -> bool:
                assert run.poll() is None, (tmp_path / "run.log").read_text()[-2000:]
                return page.evaluate("ronde.map && ronde.map.name")

            _until("the building drawn", drawn)
            speed = f"document.getElementById('speed').value = '{SPEED:g}'; "
            speed += "document.getElementById('speed').dispatchEvent(new Event('change'))"

            def paced() -> bool:  # the page's speed control, until the sim answers it
                page.evaluate(speed)
                time.sleep(0.3)
                return page.evaluate(f"{PACE} && {PACE}.speed") == SPEED

            _until("the sim paced from the page", paced, 60)
            assert page.evaluate(f"{PACE}.pacing") == "lockstep"
            assert page.evaluate(PAGE_T) < 25  # paced before the robot leaves
            _moves(page)
            _until("the event log filled", lambda: page.evaluate("ronde.lines") >= 3, 30)
            log = page.evaluate("document.getElementById('log').textContent")
            assert "door d-vision closed" in log and "intruder i1 enters" in log
            _pause_stops_the_clock(page, clocks, "lockstep")
            shot = page.screenshot(tmp_path / "view.png")
            assert shot[:8] == b"\x89PNG\r\n\x1a\n" and len(shot) > 10_000
            assert run.wait(timeout=120) == 0, (tmp_path / "run.log").read_text()[-2000:]
            tasks = page.evaluate("document.getElementById('tasks').textContent")
            assert "r1 t1: done" in tasks and "r1 t2: done" in tasks

            # the same page shows the replay of the run, a new run to it
            lines = page.evaluate("ronde.lines")
            replay = start_ronde(
                "replay", run_dir / "run.mcap", "--rate", "2", "--listen", hub,
                stdout=logs["replay"], stderr=subprocess.STDOUT,
            )  # fmt: skip
            processes.append(replay)
            _until(
                "the replay paced", lambda: page.evaluate(f"{PACE} && {PACE}.pacing") == "replay"
            )
            _until("the replay's clock from its start", lambda: 0 < page.evaluate(PAGE_T) < 20, 30)
            _moves(page)
            _until("the replay's events logged", lambda: page.evaluate("ronde.lines") > lines, 30)
            _pause_stops_the_clock(page, clocks, "replay")
            assert replay.wait(timeout=120) == 0, (tmp_path / "replay.log").read_text()[-2000:]
            assert page.evaluate("ronde.errors") == []  # the page's script threw nothing

        # what the page may send that is wrong gets a clear answer, and the view lives on
        status, answer = _post(url + "control", b'{"v": 1, "op": "faster"}')
        assert status == 400 and "SimControl.op" in answer["error"]
        status, answer = _post(url + "control", b'{"v": 1, "op": "pause"}', "text/plain")
        assert status == 400 and "Content-Type: expected application/json" in answer["error"]
        status, answer = _post(url + "control", b'{"v": 1, "op": "pause"}')
        assert status == 503 and "no sim or replay answered" in answer["error"]
        clocks.session.put("ronde/r1/sim/clock", b"garbage")
        with urllib.request.urlopen(url + "state") as state:
            assert json.load(state)["map"]["name"] == "lifia-lab"
        assert view.poll() is None  # it outlived the run and the replay
        view.send_signal(signal.SIGINT)
        assert view.wait(timeout=20) == 0
    finally:
        clocks.session.close()
        for process in processes:
            if process.poll() is None:
                process.kill()
                process.wait()
        for file in logs.values():
            file.close()
    assert "Traceback" not in (tmp_path / "view.log").read_text()


def test_a_port_taken_is_refused_naming_it(hub: str) -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        done = run_ronde("view", "--connect", hub, "--port", port, timeout=60)
    assert done.returncode == 2
    assert f"--port: cannot serve on {port}: Address already in use" in done.stderr
    assert "Traceback" not in done.stderr
