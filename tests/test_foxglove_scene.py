"""The Foxglove translation (ronde.foxglove.scene): the map, poses and their ellipses, the
sonar scan, the model's segments and the log, each decoded against its Foxglove schema;
and the recording that carries them beside ronde's own channels."""

from __future__ import annotations

import functools
import itertools
import math
from collections import Counter
from pathlib import Path
from typing import Any

import pytest
from mcap.reader import make_reader
from mcap.records import Schema
from mcap_protobuf.decoder import DecoderFactory

from ronde import wire
from ronde.demo import DEMO_BUILDING
from ronde.foxglove.scene import POSE_EVERY, Scene, ellipse, topics
from ronde.places.load import load_network
from ronde.recording import Recording, read_recording
from ronde.robot import RobotConfig, SonarMount

NETWORK = load_network(DEMO_BUILDING)
START = 1_797_000_000 * 10**9  # a real date, in ns
COV = [[0.01, 0.0, 0.0], [0.0, 0.0025, 0.0], [0.0, 0.0, 0.001]]


def decoded(message: Any) -> Any:
    """A Foxglove message decoded from its bytes against its own schema."""
    schema = message.get_schema()
    found = Schema(id=1, name=schema.name, encoding=schema.encoding, data=schema.data)
    decoder = DecoderFactory().decoder_for("protobuf", found)
    assert decoder is not None
    return decoder(message.encode())


def pose(t: float, x: float = 1.0, y: float = 2.0, theta: float = 0.5, cov=COV) -> bytes:
    return wire.encode(
        wire.Pose(t=t, x=x, y=y, theta=theta, cov=cov, v_s=0.0, v_theta=0.0,
                  move_state="HOLD", turn_state="HOLD")
    )  # fmt: skip


def by_topic(outs: list) -> dict[str, Any]:
    return {out.topic: decoded(out.message) for out in outs}


def test_the_map_draws_every_wall_door_place_route_and_beacon() -> None:
    [(topic, update, t)] = Scene(NETWORK, START).map()
    assert (topic, t) == ("/map", 0.0)
    entities = {e.id: e for e in decoded(update).entities}
    pieces = sum(len(wall) - 1 for wall in NETWORK.walls)
    assert len(entities["walls"].lines[0].points) == 2 * pieces
    assert len(entities["routes"].lines[0].points) == 2 * len(NETWORK.routes)
    places = entities["places"]
    assert sorted(text.text for text in places.texts) == sorted(NETWORK.places)
    radii = sorted(round(c.size.x / 2, 6) for c in places.cylinders)
    assert radii == sorted(round(p.radius, 6) for p in NETWORK.places.values())
    assert len(entities["beacons"].spheres) == len(NETWORK.beacons)
    for name, door in NETWORK.doors.items():
        drawn = entities[f"door:{name}"]
        (ax, ay), (bx, by) = door.segment
        assert [(p.x, p.y) for p in drawn.lines[0].points] == [(ax, ay), (bx, by)]
        assert drawn.texts[0].text == f"{name} ({'open' if door.open else 'closed'})"
    assert {e.frame_id for e in entities.values()} == {NETWORK.frame}
    assert entities["walls"].timestamp.seconds == START // 10**9


def test_a_pose_moves_the_robot_frame_and_draws_its_two_sigma_ellipse() -> None:
    scene = Scene(NETWORK, START)
    found = by_topic(scene.take("ronde/r1/vehicle/pose", pose(3.2)))
    [moved] = found["/tf"].transforms
    assert (moved.parent_frame_id, moved.child_frame_id) == (NETWORK.frame, "r1")
    assert (moved.translation.x, moved.translation.y) == (1.0, 2.0)
    assert 2 * math.atan2(moved.rotation.z, moved.rotation.w) == pytest.approx(0.5)
    assert moved.timestamp.seconds * 10**9 + moved.timestamp.nanos == START + 3_200_000_000
    entities = {e.id: e for e in found["/r1/robot"].entities}
    assert entities["body"].frame_id == "r1" and entities["body"].frame_locked
    assert entities["body"].cubes[0].size.x == pytest.approx(RobotConfig().length)
    [sphere] = entities["covariance"].spheres
    # 2 sigma each side: diameters 4 sqrt(0.01) along x and 4 sqrt(0.0025) along y
    assert (sphere.size.x, sphere.size.y) == (pytest.approx(0.4), pytest.approx(0.2))
    assert (sphere.pose.position.x, sphere.pose.position.y) == (1.0, 2.0)


def test_the_ellipse_is_the_covariance_eigen_decomposition() -> None:
    c, s = math.cos(0.7), math.sin(0.7)
    major, minor = 0.04, 0.01  # variances along the axes
    cov = [
        [c * c * major + s * s * minor, c * s * (major - minor), 0.0],
        [c * s * (major - minor), s * s * major + c * c * minor, 0.0],
        [0.0, 0.0, 0.0],
    ]
    across, along, angle = ellipse(cov)
    assert (across, along) == (pytest.approx(0.8), pytest.approx(0.4))
    assert angle == pytest.approx(0.7)


def test_poses_are_spaced_and_one_too_soon_is_not_even_decoded() -> None:
    scene = Scene(NETWORK, START)
    times = [0.08 * k for k in range(1, 30)]
    kept = [t for t in times if scene.take("ronde/r1/vehicle/pose", pose(t))]
    assert all(b - a >= POSE_EVERY - 1e-9 for a, b in itertools.pairwise(kept))
    assert len(kept) >= 29 * 0.08 / (POSE_EVERY + 0.08)
    assert scene.take("ronde/r1/vehicle/pose", b"not json", t=kept[-1] + 0.01) == []


def test_the_latest_truth_rides_with_the_next_pose() -> None:
    scene = Scene(NETWORK, START)
    found = by_topic(scene.take("ronde/r1/vehicle/pose", pose(1.0)))
    assert [t.child_frame_id for t in found["/tf"].transforms] == ["r1"]  # no truth yet
    for t, x in ((1.04, 3.0), (1.12, 3.5)):
        truth = wire.encode(wire.Truth(t=t, x=x, y=4.0, theta=1.0))
        assert scene.take("ronde/r1/sim/truth", truth) == []
    found = by_topic(scene.take("ronde/r1/vehicle/pose", pose(1.2)))
    estimate, true = found["/tf"].transforms
    assert (estimate.child_frame_id, true.child_frame_id) == ("r1", "r1/truth")
    assert (true.translation.x, true.translation.y) == (3.5, 4.0)
    outline = {e.id: e for e in found["/r1/robot"].entities}["truth"]
    assert outline.frame_id == "r1/truth" and len(outline.lines[0].points) == 4


def test_a_sonar_report_is_a_scan_from_the_robot_origin() -> None:
    mounts = RobotConfig().sonars
    batch = wire.SonarBatch(
        t=2.4,
        ranges=[
            wire.SonarRange(t=2.2, sensor=3, range=1.5),
            wire.SonarRange(t=2.3, sensor=7, range=None),
            wire.SonarRange(t=2.3, sensor=40, range=1.0),  # no such sonar
        ],
    )
    [(topic, scan, t)] = Scene(NETWORK, START).take("ronde/r1/sim/sonar", wire.encode(batch))
    found = decoded(scan)
    assert (topic, t, found.frame_id) == ("/r1/sonar", 2.4, "r1")
    assert len(found.ranges) == len(mounts)
    assert found.end_angle == pytest.approx(2 * math.pi * 23 / 24)
    assert found.ranges[3] == pytest.approx(math.hypot(mounts[3].x, mounts[3].y) + 1.5)
    # where the scan puts sonar 3's echo is where the sonar heard it
    bearing = found.start_angle + 3 * (found.end_angle - found.start_angle) / 23
    echo = (
        mounts[3].x + 1.5 * math.cos(mounts[3].theta),
        mounts[3].y + 1.5 * math.sin(mounts[3].theta),
    )
    drawn = (found.ranges[3] * math.cos(bearing), found.ranges[3] * math.sin(bearing))
    assert drawn == (pytest.approx(echo[0]), pytest.approx(echo[1]))
    assert sum(not math.isnan(r) for r in found.ranges) == 1  # 7 heard nothing


def test_a_ring_a_scan_cannot_hold_is_refused() -> None:
    skewed = RobotConfig(sonars=(SonarMount(x=0.5, y=0.2, theta=0.0),))
    with pytest.raises(ValueError, match="sonar 0"):
        Scene(NETWORK, START, skewed)


def test_the_model_segments_are_lines_shaded_by_confidence() -> None:
    model = {
        "v": 1,
        "t": 7.0,
        "segments": [
            {"id": 1, "c": [0, 0], "rho": 1.0, "alpha": 0.0, "cov": [[0, 0], [0, 0]],
             "a": [1.0, 0.0], "b": [1.0, 2.0], "confidence": 5, "explained": "wall:0.1"},
            {"id": 2, "c": [0, 0], "rho": 2.0, "alpha": 0.0, "cov": [[0, 0], [0, 0]],
             "a": [2.0, 0.0], "b": [2.0, 1.0], "confidence": 1},
        ],
    }  # fmt: skip
    payload = wire.msgspec.json.encode(model)
    [(topic, update, t)] = Scene(NETWORK, START).take("ronde/r1/perception/model", payload)
    [line] = decoded(update).entities[0].lines
    assert (topic, t) == ("/r1/model", 7.0)
    assert [(p.x, p.y) for p in line.points] == [(1, 0), (1, 2), (2, 0), (2, 1)]
    assert line.colors[0].a == pytest.approx(1.0) and line.colors[2].a < 0.5
    assert line.colors[0].r != line.colors[2].r  # explained, unexplained


def test_events_make_log_lines_and_a_door_event_redraws_the_door() -> None:
    scene = Scene(NETWORK, START)
    door = next(iter(NETWORK.doors))

    def logged(key: str, message: wire.Message) -> list[Any]:
        return [decoded(out.message) for out in scene.take(key, wire.encode(message))]

    goal = wire.SupervisorEvent(
        t=1.0, kind="goal", task="t1", detail={"goal": "g1", "status": "selected"}
    )
    [line] = logged("ronde/r1/supervisor/events", goal)
    assert (line.level, line.name) == (1, "r1/supervisor")  # DEBUG
    [line] = logged(
        "ronde/r1/supervisor/alarms",
        wire.Alarm(t=2.0, event="intruder", region="east-wing", x=1.0, y=2.0),
    )
    assert line.level == 3 and line.message.startswith("ALARM intruder in east-wing")  # WARNING
    refused = wire.SupervisorEvent(
        t=3.0, kind="command-refused", detail={"command": "m", "error": "no"}
    )
    assert logged("ronde/r1/supervisor/events", refused)[0].level == 4  # ERROR
    walking = wire.SimEvent(
        t=3.0, kind="intruder", detail={"name": "v", "state": "move", "x": 1, "y": 1}
    )
    assert logged("ronde/r1/sim/events", walking) == []
    closed = wire.SimEvent(t=4.0, kind="door", detail={"door": door, "open": False})
    update, line = logged("ronde/r1/sim/events", closed)
    assert update.entities[0].id == f"door:{door}"
    assert update.entities[0].texts[0].text == f"{door} (closed)"
    assert line.message == f"door {door} closed" and line.level == 2  # INFO
    redrawn = {e.id: e for e in decoded(scene.map()[0].message).entities}
    assert redrawn[f"door:{door}"].texts[0].text == f"{door} (closed)"


def test_garbage_and_keys_it_does_not_draw_make_nothing() -> None:
    scene = Scene(NETWORK, START)
    for key, payload in (
        ("ronde/r1/vehicle/pose", b"{not json"),
        ("ronde/r1/sim/sonar", b'{"v": 1, "t": "soon", "ranges": []}'),
        ("ronde/r1/supervisor/events", b"[]"),
        ("ronde/r1/sim/encoders", b'{"v": 1, "t": 1.0, "left": 1, "right": 2}'),
        ("elsewhere/r1/vehicle/pose", pose(1.0)),
    ):
        assert scene.take(key, payload) == [], key


def test_a_recording_of_a_building_carries_foxglove_channels_beside_ronde_s(tmp_path: Path) -> None:
    path = tmp_path / "run.mcap"
    fired = [wire.SonarRange(t=0.2, sensor=0, range=2.0)]
    finished = wire.SupervisorEvent(t=0.4, kind="mission-finished")
    ours = [
        ("ronde/r1/vehicle/pose", pose(0.08), 0.08),
        ("ronde/r1/sim/sonar", wire.encode(wire.SonarBatch(t=0.24, ranges=fired)), 0.24),
        ("ronde/r1/vehicle/pose", pose(0.32), 0.32),
        ("ronde/r1/supervisor/events", wire.encode(finished), 0.4),
    ]
    with Recording(path, start=START, beside=functools.partial(Scene, NETWORK)) as recording:
        for key, payload, t in ours:
            recording.add(key, payload, t, checked=True)
    assert [(k, p) for k, p, _ in read_recording(path)] == [(k, p) for k, p, _ in ours]
    heard: Counter[tuple[str, str]] = Counter()
    with path.open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for schema, channel, message, found in reader.iter_decoded_messages(
            topics=list(topics(["r1"]))
        ):
            heard[channel.topic, schema.name] += 1
            assert message.log_time >= START
            if channel.topic == "/log":
                assert found.message == "mission finished"
    assert heard == {
        ("/map", "foxglove.SceneUpdate"): 1,
        ("/tf", "foxglove.FrameTransforms"): 2,
        ("/r1/robot", "foxglove.SceneUpdate"): 2,
        ("/r1/sonar", "foxglove.LaserScan"): 1,
        ("/log", "foxglove.Log"): 1,
    }
