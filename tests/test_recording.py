"""Recordings: what a sim hears and says, in MCAP, stamped as a real date, read back (a file
cut short, up to its last flush) and merged in sim-time order."""

from __future__ import annotations

import json
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader

from ronde import wire
from ronde.bus import peer_options
from ronde.demo import DEMO_BUILDING
from ronde.missions.planner import plan_mission
from ronde.missions.taskfile import parse_mission
from ronde.node import Node
from ronde.places.graph import build_graph
from ronde.places.load import load_network
from ronde.recording import (
    RAW,
    TIME,
    Recording,
    RecordingError,
    check_recording,
    read_attachments,
    read_recording,
)
from ronde.run import read_logs
from ronde.supervisor.node import plan_message

from helpers import drive, robot_processes


def test_a_recording_reads_back_key_payload_and_sim_time(tmp_path: Path) -> None:
    path = tmp_path / "r1.mcap"
    with Recording(path) as recording:
        recording.add("ronde/r1/sim/clock", b'{"t": 0.08, "tick": 1}', 0.08)
        recording.add("ronde/r1/vehicle/cmd-log", b"not json at all", 0.08)
        recording.add("ronde/r1/sim/clock", b'{"t": 0.16, "tick": 2}', 0.16)
    assert list(read_recording(path)) == [
        ("ronde/r1/sim/clock", b'{"t": 0.08, "tick": 1}', 80_000_000),
        ("ronde/r1/vehicle/cmd-log", b"not json at all", 80_000_000),
        ("ronde/r1/sim/clock", b'{"t": 0.16, "tick": 2}', 160_000_000),
    ]


def test_log_times_are_the_recordings_wall_clock_start_plus_the_sim_time(tmp_path: Path) -> None:
    path = tmp_path / "r1.mcap"
    before = time.time_ns()
    with Recording(path) as recording:
        recording.add("ronde/r1/sim/clock", b'{"t": 0.08, "tick": 1}', 0.08)
    with path.open("rb") as stream:
        reader = make_reader(stream)
        [(_, _, message)] = list(reader.iter_messages())
        [metadata] = list(reader.iter_metadata())
    assert metadata.name == TIME
    start = int(metadata.metadata["start_ns"])
    assert before <= start <= time.time_ns()
    assert metadata.metadata["start"].startswith(time.strftime("%Y-", time.gmtime(start / 1e9)))
    assert message.log_time == message.publish_time == start + 80_000_000


def test_a_recording_carries_files(tmp_path: Path) -> None:
    with Recording(tmp_path / "run.mcap", start=5_000_000_000) as recording:
        recording.attach("/runs/a/run.json", b'{"seed": 0}', "application/json")
        recording.add("ronde/r1/sim/clock", b'{"t": 1.0}', 1.0)
    [carried] = read_attachments(tmp_path / "run.mcap")
    assert (carried.name, carried.data, carried.media_type) == (
        "/runs/a/run.json",
        b'{"seed": 0}',
        "application/json",
    )


def test_a_recording_never_finished_reads_up_to_its_last_flush(tmp_path: Path) -> None:
    path = tmp_path / "r1.mcap"
    recording = Recording(path)
    for tick in range(1, 4):
        recording.add("ronde/r1/sim/clock", json.dumps({"t": tick * 0.08}).encode(), tick * 0.08)
    recording.flush()
    recording.add("ronde/r1/sim/clock", b'{"t": 0.32}', 0.32)  # in a chunk not yet written
    assert [stamp for _, _, stamp in read_recording(path)] == [80_000_000, 160_000_000, 240_000_000]
    with path.open("ab") as cut:
        cut.write(b"\x06\x00\x10")  # a record's first bytes, as a kill mid-write leaves them
    assert len(list(read_recording(path))) == 3
    recording.close()


def test_what_is_no_recording_is_refused_by_name(tmp_path: Path) -> None:
    (tmp_path / "notes.txt").write_text("not a recording")
    with pytest.raises(RecordingError, match=r"notes\.txt: not an MCAP file"):
        check_recording(tmp_path / "notes.txt")
    with pytest.raises(RecordingError, match=r"gone\.mcap: cannot read: No such file"):
        check_recording(tmp_path / "gone.mcap")


def test_what_is_no_message_goes_on_a_raw_channel_and_a_flood_is_not_recorded(
    tmp_path: Path,
) -> None:
    path = tmp_path / "r1.mcap"
    clock = wire.encode(wire.Clock(t=0.08, tick=1, dt=0.08))
    with Recording(path) as recording:
        recording.add("ronde/r1/sim/clock", clock, 0.08)
        recording.add("ronde/r1/sim/clock", b"\xff\xfe garbage", 0.08)
        recording.add("ronde/r1/sim/clock", b'{"t": "soon"}', 0.08)
        recording.add("ronde/r1/sim/clock", b"A" * (wire.MAX_PAYLOAD + 1), 0.08)
        recording.add("ronde/r1/sim/clock", clock, 0.16, checked=True)
    with path.open("rb") as stream:
        found = [
            (channel.message_encoding, message.data)
            for _, channel, message in make_reader(stream).iter_messages()
        ]
    assert found == [
        ("json", clock),
        (RAW, b"\xff\xfe garbage"),
        (RAW, b'{"t": "soon"}'),
        ("json", clock),
    ]


def test_the_plan_a_supervisor_announces_is_read_back_from_its_robots_recording(
    tmp_path: Path,
) -> None:
    network = load_network(DEMO_BUILDING)
    mission = parse_mission("be at office-3 during 00:01:30-00:02:30\n")
    plan = plan_mission(mission, network, build_graph(network), "corridor-1")
    announced = plan_message(plan, 0.0)
    path = tmp_path / "r1.mcap"
    with Recording(path) as recording:
        recording.add("ronde/r1/supervisor/plan", wire.encode(announced), 0.0, checked=True)
    found = read_logs(path, ["r1"])["r1"].plan
    assert found == announced
    assert found is not None and (found.distance, found.duration) == (plan.distance, plan.duration)
    assert [(s.kind, tuple(s.places), s.end) for s in found.subgoals] == [
        (str(s.kind), s.places, s.end) for s in plan.subgoals
    ]


@pytest.mark.processes
@pytest.mark.timeout(120)
def test_the_sim_records_what_it_says_and_what_it_hears(tmp_path: Path) -> None:
    path = tmp_path / "r1.mcap"
    with robot_processes(seed=3, record=path) as launch:
        run = drive(launch, "m 1, 0.4, 0.4")
        with Node("asker", "r1", peer_options(connect=(launch.hub,))) as node:
            request = wire.encode(wire.LockstepRequest(op="status", node="asker"))
            status = wire.decode(node.get(node.keys.lockstep, request, 2.0)[0], wire.Reply)
        assert launch.stop() == {"sim": 0, "vehicle": 0}
    assert run.truth is not None and status.ok and status.t is not None
    assert status.t >= run.truth.t > 2.0
    messages = list(read_recording(path))
    keys = {key for key, _, _ in messages}
    for key in ("sim/clock", "sim/encoders", "sim/truth", "vehicle/pose", "vehicle/motors"):
        assert f"ronde/r1/{key}" in keys, key
    stamps = [stamp for _, _, stamp in messages]
    assert stamps == sorted(stamps)
    last_truth = [p for k, p, _ in messages if k == "ronde/r1/sim/truth"][-1]
    assert wire.decode(last_truth, wire.Truth).t >= run.truth.t
