"""A run and its replay watched in Foxglove: a WebSocket client subscribes to `ronde run
--foxglove` and `ronde replay --foxglove` and decodes what they serve; the run's run.mcap
carries the same channels; and the console of a run, at its three levels, on a terminal
and off one."""

from __future__ import annotations

import os
import pty
import re
import socket
import subprocess
import threading
from collections import Counter
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from ronde.foxglove.scene import topics
from ronde.launch import free_port
from ronde.recording import Recording, read_recording

from foxglove_client import SUBPROTOCOLS, Heard, listen
from helpers import RONDE, run_ronde, start_ronde

pytestmark = pytest.mark.processes

MISSION = "be at corridor-4 during +15s-+25s\nsignal intruder within east-wing during +0s-+25s\n"
WORLD = "- {at: 5, door: d-robotics, open: false}\n"
ANY_PORT = "tcp/127.0.0.1:0"
CONTROL = "\x1b"  # what a progress display would leave: escape sequences


@pytest.fixture(scope="module")
def short(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """A short mission (25 sim s, a door closing at 5 s), and its world script."""
    folder = tmp_path_factory.mktemp("short")
    (folder / "short.mission").write_text(MISSION)
    (folder / "short.world.yaml").write_text(WORLD)
    return folder / "short.mission", folder / "short.world.yaml"


def _fly(short: tuple[Path, Path], out: Path, *more: str) -> list[str]:
    mission, world = short
    return [
        "run",
        str(mission),
        "--world",
        str(world),
        "--out",
        str(out),
        "--listen",
        ANY_PORT,
        *more,
    ]


@pytest.fixture(scope="module")
def watched(
    short: tuple[Path, Path], tmp_path_factory: pytest.TempPathFactory
) -> tuple[subprocess.CompletedProcess[str], Heard, Path]:
    """The short run flown with --foxglove while a client listens to it to the end: the
    run's output, what the client heard, and the run's folder."""
    out = tmp_path_factory.mktemp("watched")
    port = free_port()
    heard: list[Heard] = []
    client = threading.Thread(
        target=lambda: heard.append(listen(f"ws://127.0.0.1:{port}", lambda h: False, 90))
    )
    client.start()
    done = run_ronde(*_fly(short, out, "--foxglove", str(port)), timeout=120)
    client.join(timeout=30)
    return done, heard[0], out


def test_a_client_of_the_run_s_foxglove_server_sees_the_map_the_robot_and_the_events(
    watched: tuple[subprocess.CompletedProcess[str], Heard, Path],
) -> None:
    done, heard, _ = watched
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert heard.subprotocol in SUBPROTOCOLS
    assert heard.schemas == {
        "/map": "foxglove.SceneUpdate",
        "/tf": "foxglove.FrameTransforms",
        "/log": "foxglove.Log",
        "/r1/robot": "foxglove.SceneUpdate",
        "/r1/sonar": "foxglove.LaserScan",
        "/r1/model": "foxglove.SceneUpdate",
    }
    drawn = {e.id for update in heard.messages["/map"] for e in update.entities}
    assert {"walls", "routes", "places", "door:d-robotics", "door:d-vision"} <= drawn
    moves = [t for m in heard.messages["/tf"] for t in m.transforms if t.child_frame_id == "r1"]
    assert len(moves) > 20 and len({(t.translation.x, t.translation.y) for t in moves}) > 5
    robot = {e.id for update in heard.messages["/r1/robot"] for e in update.entities}
    assert {"body", "covariance", "truth"} <= robot
    assert all(len(scan.ranges) == 24 for scan in heard.messages["/r1/sonar"])
    said = [line.message for line in heard.messages["/log"]]
    assert "door d-robotics closed" in said and "goal g1 route (t1): formulated" in said
    assert heard.times and heard.times == sorted(heard.times)


def test_the_run_s_recording_carries_the_foxglove_channels_and_its_own_unchanged(
    watched: tuple[subprocess.CompletedProcess[str], Heard, Path],
) -> None:
    _, _, out = watched
    counted: Counter[str] = Counter()
    with (out / "run.mcap").open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _, channel, _, found in reader.iter_decoded_messages(topics=list(topics(["r1"]))):
            counted[channel.topic] += 1
            if channel.topic == "/r1/sonar":
                assert len(found.ranges) == 24
    assert counted["/map"] == 2  # the map, and the door that closed
    # the estimate (and the truth with it) at about the sonar reports' pace
    assert counted["/r1/sonar"] > 60 and abs(counted["/tf"] - counted["/r1/sonar"]) <= 3
    assert counted["/log"] > 10
    keys = {key for key, _, _ in read_recording(out / "run.mcap")}
    assert all(key.startswith("ronde/r1/") for key in keys)
    assert {"ronde/r1/vehicle/pose", "ronde/r1/sim/sonar", "ronde/r1/supervisor/events"} <= keys


def test_the_run_tells_what_a_user_acts_on_and_not_the_goals_lifecycle(
    watched: tuple[subprocess.CompletedProcess[str], Heard, Path],
) -> None:
    done, _, _ = watched
    assert "00:00:05.0 door d-robotics closed" in done.stdout
    assert "mission finished" in done.stdout
    assert "goal g1" not in done.stdout and "formulated" not in done.stdout
    assert "Foxglove: open the connection ws://127.0.0.1:" in done.stdout
    assert "success" in done.stdout
    assert CONTROL not in done.stdout  # not a terminal: no progress display


def test_verbose_tells_the_goals_lifecycle_and_quiet_the_verdicts_alone(
    short: tuple[Path, Path], tmp_path: Path
) -> None:
    verbose = run_ronde(*_fly(short, tmp_path / "verbose", "--verbose"), timeout=120)
    assert verbose.returncode == 0, verbose.stderr[-2000:]
    for line in (
        "goal g1 route (t1): formulated",
        "goal g1 route (t1): dispatched",
        "plan from dock",
    ):
        assert line in verbose.stdout, line
    assert "door d-robotics closed" in verbose.stdout
    quiet = run_ronde(*_fly(short, tmp_path / "quiet", "--quiet"), timeout=120)
    assert quiet.returncode == 0, quiet.stderr[-2000:]
    assert "success" in quiet.stdout
    for line in ("door d-robotics", "mission finished", "goal g1", "listening on"):
        assert line not in quiet.stdout, line
    assert CONTROL not in verbose.stdout + quiet.stdout
    both = run_ronde(*_fly(short, tmp_path / "both", "--verbose", "--quiet"))
    assert both.returncode == 2 and "--verbose and --quiet" in both.stderr


def test_a_foxglove_client_of_a_replay_hears_it_all(
    watched: tuple[subprocess.CompletedProcess[str], Heard, Path],
) -> None:
    _, live, out = watched
    port = free_port()
    replay = start_ronde(
        "replay", out / "run.mcap", "--rate", "10", "--listen", ANY_PORT, "--foxglove", str(port),
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    try:
        heard = listen(f"ws://127.0.0.1:{port}", lambda h: False, 60)
        told, errors = replay.communicate(timeout=60)
    finally:
        replay.kill()
    assert replay.returncode == 0, errors
    said = [line.message for line in heard.messages["/log"]]
    assert said[0].startswith("plan from dock")  # subscribed before the first: none missed
    assert "mission finished" in said
    assert len(heard.messages["/r1/sonar"]) >= len(live.messages["/r1/sonar"]) - 2
    assert "door d-robotics closed" in told and "formulated" not in told


def test_the_progress_display_shows_on_a_terminal(
    watched: tuple[subprocess.CompletedProcess[str], Heard, Path],
) -> None:
    _, _, out = watched
    leader, follower = pty.openpty()
    replay = subprocess.Popen(
        [*RONDE, "replay", str(out / "run.mcap"), "--rate", "10", "--no-wait",
         "--listen", ANY_PORT],
        stdin=subprocess.DEVNULL, stdout=follower, stderr=subprocess.DEVNULL,
        env={**os.environ, "COLUMNS": "160"},
    )  # fmt: skip
    os.close(follower)
    shown = b""
    while True:
        try:
            chunk = os.read(leader, 65536)
        except OSError:  # the replay closed the terminal
            break
        if not chunk:
            break
        shown += chunk
    os.close(leader)
    assert replay.wait(timeout=60) == 0
    assert CONTROL.encode() in shown
    text = re.sub(r"\x1b\[[0-9;?]*[A-Za-z]", "", shown.decode(errors="replace"))
    assert "sim 00:00:" in text
    assert "t1 be-at" in text and "next deadline t1 00:00:25" in text
    assert "door d-robotics closed" in text


def test_foxglove_options_that_cannot_work_are_refused(tmp_path: Path) -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        done = run_ronde("run", "--foxglove", str(port), "--out", str(tmp_path / "run"))
    assert done.returncode == 2 and f"--foxglove: cannot listen on 127.0.0.1:{port}" in done.stderr
    assert not (tmp_path / "run" / "run.mcap").exists()
    unrun = tmp_path / "unrun.mcap"
    with Recording(unrun) as recording:
        recording.add("ronde/r1/sim/clock", b'{"v": 1, "t": 0.0, "tick": 0, "dt": 0.08}', 0.0)
    done = run_ronde("replay", unrun, "--foxglove", "0", "--no-wait", "--listen", ANY_PORT)
    assert done.returncode == 2 and "--foxglove" in done.stderr and "run.json" in done.stderr
    assert "Traceback" not in done.stderr
