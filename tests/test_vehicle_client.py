"""The vehicle client against a real `ronde vehicle` (and `ronde sim`) on loopback zenoh:
replies decoded as wire.Reply, refusals as refusals, and no answer or a garbage answer as a
NoAnswer value instead of an exception."""

from __future__ import annotations

import math
import time
from collections.abc import Iterator

import pytest

from ronde import wire
from ronde.bus import hub_options, peer_options
from ronde.launch import Launch
from ronde.node import Node
from ronde.vehicle import protocol
from ronde.vehicle.client import NoAnswer, VehicleClient

from helpers import robot_processes


@pytest.fixture(scope="module")
def robot() -> Iterator[Launch]:
    with robot_processes(seed=4) as launch:
        yield launch


@pytest.mark.processes
def test_a_new_sessions_first_command_is_answered(robot: Launch) -> None:
    """No waiting for routes by hand: the client asks again until the vehicle is found."""
    with Node("client", "r1", peer_options(connect=(robot.hub,))) as node:
        answer = VehicleClient(node, timeout=10.0).send("GetEstPos")
    assert isinstance(answer, wire.Reply)
    assert answer.ok and answer.command == "GetEstPos"
    assert answer.cov is not None and len(answer.cov) == 3


@pytest.mark.processes
def test_the_writers_commands_are_taken_as_written(robot: Launch) -> None:
    pose = (10.0, 10.0, math.radians(30.0))
    cov = [[1e-4, 0.0, 0.0], [0.0, 1e-4, 0.0], [0.0, 0.0, 3e-4]]
    with Node("client", "r1", peer_options(connect=(robot.hub,))) as node:
        vehicle = VehicleClient(node, timeout=10.0)
        placed = vehicle.send(protocol.reset_pos(pose, cov))
        moved = vehicle.send(protocol.move(0.0, 0.35, 0.25))
        turned = vehicle.send(protocol.turn(0.0, 20.0, 40.0))
        stopped = vehicle.send(protocol.stop())
    assert isinstance(placed, wire.Reply) and placed.ok
    assert (placed.x, placed.y, placed.cov) == (pose[0], pose[1], cov)
    assert placed.theta == pytest.approx(pose[2], abs=1e-15)  # the vehicle wraps it
    assert isinstance(moved, wire.Reply) and (moved.d, moved.speed, moved.accel) == (0, 0.35, 0.25)
    assert isinstance(turned, wire.Reply) and (turned.speed, turned.accel) == (20.0, 40.0)
    assert isinstance(stopped, wire.Reply) and stopped.command == "stop"


@pytest.mark.processes
def test_a_refusal_is_a_reply_that_is_not_ok(robot: Launch) -> None:
    with Node("client", "r1", peer_options(connect=(robot.hub,))) as node:
        answer = VehicleClient(node, timeout=10.0).send("m fast")
    assert isinstance(answer, wire.Reply)
    assert answer.ok is False
    assert answer.error is not None and "parameter d = 'fast' is not a number" in answer.error
    assert robot.failed() == {}


def test_no_vehicle_is_a_no_answer_naming_the_key(hub: str) -> None:
    with Node("client", "r1", hub_options(listen=(hub,))) as node:
        answer = VehicleClient(node, timeout=0.5).send("GetEstPos")
    assert answer == NoAnswer(
        "GetEstPos", "no vehicle answered on ronde/r1/vehicle/cmd within 0.5 s"
    )
    assert answer.ok is False


def test_a_stopping_node_does_not_ask_again(hub: str) -> None:
    with Node("client", "r1", hub_options(listen=(hub,))) as node:
        node.stopping.set()
        start = time.monotonic()
        answer = VehicleClient(node, timeout=30.0).send("GetEstPos")
        waited = time.monotonic() - start
    assert isinstance(answer, NoAnswer)
    assert waited < 10.0  # one query, not thirty seconds of them


def test_an_answer_that_is_not_a_reply_is_a_no_answer(hub: str) -> None:
    """A peer on vehicle/cmd that answers garbage: the client says so and goes on."""
    with (
        Node("impostor", "r1", hub_options(listen=(hub,))) as impostor,
        Node("client", "r1", peer_options(connect=(hub,))) as node,
    ):
        impostor.queryable(impostor.keys.cmd, lambda payload: b'{"v": 1, "ok": "maybe"}')
        answer = VehicleClient(node, timeout=10.0).send("GetEstPos")
    assert isinstance(answer, NoAnswer)
    assert answer.error.startswith("the answer on ronde/r1/vehicle/cmd is not a vehicle reply")
    assert "Reply" in answer.error and "ok" in answer.error
