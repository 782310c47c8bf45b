"""`ronde perception` as a process, a lockstep member of `ronde sim` (which hosts the
vehicle controller): its corrections reach the vehicle, its events reach the bus, garbage
does not kill it."""

from __future__ import annotations

import json
import signal
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from ronde import wire
from ronde.bus import open_session, peer_options
from ronde.driver import Drive
from ronde.launch import Launch
from ronde.node import Node

from helpers import ARENA, drive, run_ronde

pytestmark = pytest.mark.processes

BOX = "- {at: 0, box: {x: 12.6, y: 10.1, width: 0.5, height: 0.5}}\n"


@pytest.fixture(scope="module")
def robot(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Launch]:
    """sim, vehicle and perception in the arena (a beacon mid-way up its west wall), the
    robot at its centre facing east, a box 2 m ahead of it."""
    logs = tmp_path_factory.mktemp("perception")
    world = logs / "box.yaml"
    world.write_text(BOX)
    sim = ["sim", "--places", str(ARENA), "--start", "centre", "--seed", "2", "--world", str(world)]
    sim += ["--expect", "perception", "--expect", "driver"]
    with Launch(log_dir=logs) as launch:
        launch.start("sim", sim, hub=True)
        launch.start("perception", ["perception", "--places", str(ARENA)])
        yield launch


def _cov(run: Drive) -> np.ndarray:
    return np.array(run.steps[-1].replies[0]["cov"])


def _log(launch: Launch, name: str) -> str:
    assert launch.log_dir is not None
    return (launch.log_dir / f"{name}.log").read_text(errors="replace")


def test_events_the_model_and_corrections_reach_the_bus(robot: Launch) -> None:
    """The box across the route from the centre east is reported blocked, the model (once
    every ring turn) holds it unexplained beside the walls, and a plain zenoh session's
    free-distance query finds it."""
    events: list[wire.PerceptionEvent] = []
    models: list[wire.PerceptionModel] = []
    acks: list[bytes] = []
    with Node("listener", "r1", peer_options(connect=(robot.hub,))) as listener:
        keys = listener.keys
        listener.subscribe(
            keys.all,
            {
                keys.perception_events: lambda p: events.append(
                    wire.decode(p, wire.PerceptionEvent)
                ),
                keys.model: lambda p: models.append(wire.decode(p, wire.PerceptionModel)),
                keys.ack("perception"): acks.append,
            },
        )
        # perception reports the box once, seconds of sim time but a fraction of a second
        # of wall time after the clock starts: its session must know this subscription first
        time.sleep(2.0)
        drive(robot, "ResetPos [10.0, 10.0, 0.0]")  # the sim ticks on with perception after it
        while not acks:  # perception's acknowledgements heard: its samples reach us
            assert listener.run_once(10.0), "nothing heard from perception in 10 s"
        watched = drive(robot, "GetEstSpeed", "after 8", "GetEstPos")
        listener.drain()
    assert watched.truth is not None and watched.truth.t >= 8.0
    assert events, f"no perception events; perception log:\n{_log(robot, 'perception')}"
    blocked = [e for e in events if e.kind == "route-blocked"]
    assert blocked and blocked[0].detail["route"] == ["centre", "east"]
    assert (blocked[0].x, blocked[0].y) == pytest.approx((12.35, 10.0), abs=0.2)
    assert len(models) >= 4  # one a ring turn (1.44 s) of the 8 s
    assert [m.t for m in models] == sorted(m.t for m in models)
    box = [s for s in models[-1].segments if s.explained is None and s.confidence >= 3]
    assert any(abs(s.a[0] - 12.35) < 0.1 and abs(s.b[0] - 12.35) < 0.1 for s in box)

    query = wire.FreeDistanceQuery(x=10.0, y=10.1, theta=0.0, width=0.8, reach=5.0)
    with open_session(peer_options(connect=(robot.hub,))) as session:
        free = wire.decode(_ask(session, keys.free, wire.encode(query)), wire.FreeDistance)
    assert free.distance == pytest.approx(2.35, abs=0.1) and free.explained is None

    # north, far from the beacon at (0, 10): odometry alone
    north = drive(robot, "t 90, 45, 45", "m 5, 0.5, 0.5", "GetEstPos")
    before = _cov(north)
    # west, then south to (5, 10), the beacon in sight for the last metres (only from
    # nearly head-on: the sim's line of sight to a point on a wall grazes the wall)
    back = drive(
        robot, "t 90, 45, 45", "m 5, 0.5, 0.5", "t 90, 45, 45", "m 5, 0.5, 0.5", "GetEstPos"
    )
    after = _cov(back)
    assert np.trace(after) < np.trace(before) / 3
    assert back.truth is not None
    estimate = back.steps[-1].replies[0]
    assert np.hypot(back.truth.x - estimate["x"], back.truth.y - estimate["y"]) < 0.15
    assert robot.failed() == {}


def _garbage() -> list[bytes]:
    """Batches perception must refuse: not a batch, or one its sensors could not send."""
    sighting = {"beacon": "b1", "range": -1.0, "bearing": 0.0}
    far = {"t": 1.0, "sensor": 99, "range": 1.0}
    pose = {"t": 1.0, "x": 0, "y": 0, "theta": 0, "cov": [[1.0]], "v_s": 0, "v_theta": 0}
    pose |= {"move_state": "HOLD", "turn_state": "HOLD"}
    batch = {"v": 1, "tick": 10**9, "t": 1.0, "dt": 0.08}
    return [
        b"",
        b"\xff\xfe",
        b"[1, 2]",
        b'{"v": 1, "t": 1.0}',
        json.dumps(batch | {"beacons": {"v": 1, "t": 1.0, "sightings": [sighting]}}).encode(),
        json.dumps(batch | {"sonar": [far]}).encode(),
        json.dumps(batch | {"sonar": [{"t": 1.0, "sensor": 2, "range": -2.0}]}).encode(),
        json.dumps(batch | {"poses": [pose]}).encode(),
        json.dumps(batch | {"t": "soon"}).encode(),
        json.dumps(batch | {"tick": -5}).encode(),  # implausible: refused by the wire
        b"x" * 70_000,
    ]


def test_garbage_batches_are_dropped_and_perception_goes_on(robot: Launch) -> None:
    key = wire.Keys("r1").batch("perception")
    rejected = f"rejected a message on {key}"
    with open_session(peer_options(connect=(robot.hub,))) as session:
        for _ in range(50):  # until the new session's samples are seen to reach perception
            for payload in _garbage():
                session.put(key, payload)
            time.sleep(0.1)
            if _log(robot, "perception").count(rejected) >= len(_garbage()):
                break
    again = drive(robot, "t -90, 45, 45", "m 1, 0.5, 0.5", "GetEstPos")
    assert again.steps[-1].replies[0]["ok"]
    assert robot.failed() == {}
    log = _log(robot, "perception")
    assert log.count(rejected) >= len(_garbage()), log
    for why in ("sensor: 99", "$.tick", "exceeds", "poses[0].cov"):
        assert why in log, why
    assert "Traceback" not in log


def _ask(session, key: str, payload: bytes) -> bytes:
    """The one answer to a query, asked again until the new session has found the
    queryable (for up to 10 s)."""
    for _ in range(40):
        replies = [r.ok.payload.to_bytes() for r in session.get(key, payload=payload, timeout=2.0)]
        if replies:
            (answer,) = replies
            return answer
        time.sleep(0.25)
    raise AssertionError(f"no answer on {key} in 10 s")


def _bad_queries() -> list[tuple[str, bytes, str]]:
    """(queryable, payload, what the refusal names) for queries perception must refuse."""
    keys = wire.Keys("r1")
    free = {"v": 1, "x": 10.0, "y": 10.0, "theta": 0.0, "width": 0.8, "reach": 5.0}
    near = {"v": 1, "x": 10.0, "y": 10.0, "radius": 2.0}
    return [
        (keys.free, b"", "FreeDistanceQuery"),
        (keys.free, b"[1, 2]", "FreeDistanceQuery"),
        (keys.free, json.dumps(free | {"width": -1.0}).encode(), "width"),
        (keys.free, json.dumps(free | {"reach": 1e6}).encode(), "reach"),
        (keys.free, json.dumps(free).replace('"x": 10.0', '"x": 1e999').encode(), "$.x"),
        (keys.free, json.dumps(free | {"theta": "east"}).encode(), "theta"),
        (keys.near, json.dumps(near | {"radius": 0.0}).encode(), "radius"),
        (keys.near, json.dumps({"v": 1, "x": 1.0}).encode(), "NearQuery"),
        (keys.near, b"x" * 70_000, "exceeds"),
    ]


def test_garbage_queries_are_refused_and_perception_goes_on(robot: Launch) -> None:
    with open_session(peer_options(connect=(robot.hub,))) as session:
        for key, payload, named in _bad_queries():
            reply = wire.decode(_ask(session, key, payload), wire.Reply)
            assert not reply.ok and reply.error is not None and named in reply.error, reply
        near = wire.NearQuery(x=10.0, y=10.0, radius=20.0)  # the arena
        answer = _ask(session, wire.Keys("r1").near, wire.encode(near))
    assert wire.decode(answer, wire.NearSegments).segments
    assert robot.failed() == {}
    assert "Traceback" not in _log(robot, "perception")


def test_perception_exits_within_a_second_of_sigterm(robot: Launch) -> None:
    perception = robot.processes["perception"]
    perception.send_signal(signal.SIGTERM)
    assert perception.wait(timeout=1.0) == 0


def _corrected_drive(seed: int) -> wire.Pose:
    """A fresh sim, vehicle and perception; the robot turns and drives 4 m towards the
    beacon: the estimate of the last tick."""
    sim = ["sim", "--places", str(ARENA), "--start", "centre", "--seed", str(seed)]
    sim += ["--expect", "perception", "--expect", "driver"]
    with Launch() as launch:
        launch.start("sim", sim, hub=True)
        launch.start("perception", ["perception", "--places", str(ARENA)])
        run = drive(launch, "ResetPos [10.0, 10.0, 0.0]", "t 180, 45, 45", "m 4, 0.5, 0.5")
    assert run.pose is not None
    return run.pose


def test_the_same_seed_gives_the_same_corrected_estimate() -> None:
    """Corrections take effect a fixed number of ticks after the estimate they were computed
    from, applied to that estimate: lockstep keeps them in step with it, bit for bit."""
    first, second = _corrected_drive(3), _corrected_drive(3)
    assert first == second
    # corrected: odometry alone, with the uncalibrated robot's noise rates, about 0.1
    assert np.trace(np.array(first.cov)) < 2e-3


def test_the_perception_command_names_what_is_wrong(tmp_path: Path) -> None:
    done = run_ronde("perception", "--places", str(tmp_path / "missing.yaml"))
    assert done.returncode == 2
    assert "missing.yaml" in done.stderr and "no such file" in done.stderr
    done = run_ronde("perception", "--robot", "r 1")
    assert done.returncode == 2
    assert "--robot" in done.stderr and "Traceback" not in done.stderr
