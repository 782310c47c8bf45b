"""Nodes that receive garbage on their keys keep running and keep their state."""

from __future__ import annotations

import json
import math
import time

import pytest

from ronde.bus import peer_options
from ronde.node import Node

from helpers import drive, robot_processes

pytestmark = pytest.mark.processes

GARBAGE = [
    b"",
    b"\xff\xfe",
    b"[]",
    b'{"v": 7}',
    b'{"t": "soon", "left": 1, "right": 1}',
    b'{"t": 0, "left": 1e999, "right": 0}',
    b'{"door": "nowhere", "open": false}',
    b'{"node": "ghost", "tick": -5}',
    b"x" * 70000,
]


@pytest.mark.timeout(120)
def test_sim_and_vehicle_survive_garbage_on_every_key() -> None:
    with robot_processes(seed=2) as launch:
        before = drive(launch, "GetEstPos").steps[0].replies[0]
        with Node("vandal", "r1", peer_options(connect=(launch.hub,))) as node:
            keys = node.keys
            for _ in range(100):  # wait until this session reaches the sim
                if node.get(keys.lockstep, b"garbage", 0.5):
                    break
                time.sleep(0.05)
            for key in (keys.motors, keys.doors, keys.ack("vandal"), keys.encoders, keys.pose):
                for payload in GARBAGE:
                    node._session().put(key, payload)
            for payload in (b"", b"{", b'{"op": "dance", "node": "x"}', b'{"op": "join"}'):
                replies = node.get(keys.lockstep, payload, 2.0)
                assert replies and json.loads(replies[0])["ok"] is False, payload
            wrong = (b"", b"{", b'{"v": 1, "op": "dance"}', b'{"v": 1, "op": "speed", "speed": -2}')
            for payload in wrong:
                replies = node.get(keys.control, payload, 2.0)
                assert replies and json.loads(replies[0])["ok"] is False, payload
            status = json.loads(node.get(keys.control, b'{"v": 1, "op": "status"}', 2.0)[0])
            assert (status["paused"], status["speed"]) == (False, 0.0)  # nothing changed
        time.sleep(0.5)
        assert launch.failed() == {}
        after = drive(launch, "GetEstPos").steps[0].replies[0]
        assert (after["x"], after["y"], after["theta"]) == (
            before["x"],
            before["y"],
            before["theta"],
        )
        run = drive(launch, "m 1, 0.4, 0.4")
        assert run.truth is not None
        assert math.hypot(run.truth.x - 10.0, run.truth.y - 10.0) == pytest.approx(1.0, abs=0.02)
        assert launch.failed() == {}
