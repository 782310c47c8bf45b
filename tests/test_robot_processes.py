"""The simulated robot through real processes and real zenoh: `ronde sim` + `ronde vehicle`."""

from __future__ import annotations

import json
import math
import time
from collections.abc import Iterator

import numpy as np
import pytest

from ronde.bus import peer_options
from ronde.driver import Drive
from ronde.launch import Launch
from ronde.node import Node

from helpers import drive, robot_processes

pytestmark = pytest.mark.processes


@pytest.fixture(scope="module")
def robot() -> Iterator[Launch]:
    with robot_processes(seed=3) as launch:
        yield launch


Pose3 = tuple[float, float, float]


def _truth(run: Drive) -> Pose3:
    assert run.truth is not None
    return run.truth.x, run.truth.y, run.truth.theta


def _moved(before: Pose3, after: Pose3) -> tuple[float, float]:
    distance = math.hypot(after[0] - before[0], after[1] - before[1])
    turned = math.degrees(math.remainder(after[2] - before[2], math.tau))
    return distance, turned


def _estimate(launch: Launch) -> dict[str, object]:
    return drive(launch, "GetEstPos").steps[0].replies[0]


def test_move_two_metres_in_truth(robot: Launch) -> None:
    before = _truth(drive(robot, "GetEstSpeed"))
    run = drive(robot, "m 2, 0.4, 0.4")
    distance, turned = _moved(before, _truth(run))
    assert distance == pytest.approx(2.0, abs=0.02)
    assert abs(turned) < 2.2  # 3 sigma of 2 m of heading drift (k_drift = 0.25 deg^2/m)
    assert run.steps[0].replies == [
        {"v": 1, "ok": True, "command": "move", "d": 2.0, "speed": 0.4, "accel": 0.4}
    ]
    states = {p.move_state for p in run.poses}
    assert {"ACCEL", "MOVE", "DECCEL", "HOLD"} <= states


def test_turn_ninety_degrees_in_truth(robot: Launch) -> None:
    before = _truth(drive(robot, "GetEstSpeed"))
    run = drive(robot, "t 90, 45, 45")
    distance, turned = _moved(before, _truth(run))
    assert turned == pytest.approx(90.0, abs=1.0)
    assert distance < 0.02


def test_turn_while_moving_runs_both(robot: Launch) -> None:
    before = _truth(drive(robot, "GetEstSpeed"))
    run = drive(robot, "m 1.5, 0.3, 0.3 & t -90, 30, 30")
    distance, turned = _moved(before, _truth(run))
    assert turned == pytest.approx(-90.0, abs=2.0)  # 3 sigma of rotation and 1.5 m of drift
    assert 0.8 < distance < 1.5  # an arc: shorter chord than the 1.5 m travelled
    both = [p for p in run.poses if p.move_state != "HOLD" and p.turn_state != "HOLD"]
    assert len(both) > 10


def test_stop_halts_within_the_deceleration_distance(robot: Launch) -> None:
    run = drive(robot, "m 4, 0.5, 0.5", "after 3", "stop")
    stop = run.steps[1]
    assert stop.truth_at_send is not None
    at_stop = (stop.truth_at_send.x, stop.truth_at_send.y, stop.truth_at_send.theta)
    coasted, _ = _moved(at_stop, _truth(run))
    # v^2 / 2a, and two 80 ms cycles at 0.5 m/s: the stop is read on the next cycle, and
    # the wheels take the orders of a cycle on the one after it (the sim's actuation delay)
    assert 0.05 < coasted <= 0.5**2 / (2 * 0.5) + 2 * 0.5 * 0.08
    assert all(p.move_state == "HOLD" for p in run.poses[-3:])


def test_defaults_keep_the_last_values(robot: Launch) -> None:
    run = drive(robot, "m", "t")
    move, turn = run.steps[0].replies[0], run.steps[1].replies[0]
    assert move["command"] == "move" and move["d"] > 0
    assert turn["command"] == "turn" and turn["d"] != 0
    again = drive(robot, "mo 0.5, 0.2", "m")
    assert again.steps[1].replies[0] == again.steps[0].replies[0]
    assert again.steps[1].replies[0]["accel"] == move["accel"]
    assert again.steps[1].replies[0]["speed"] == 0.2


def test_covariance_grows_with_distance(robot: Launch) -> None:
    first = np.array(_estimate(robot)["cov"])
    drive(robot, "m 1, 0.4, 0.4")
    second = np.array(_estimate(robot)["cov"])
    drive(robot, "m 1, 0.4, 0.4")
    third = np.array(_estimate(robot)["cov"])
    assert np.trace(first) < np.trace(second) < np.trace(third)


def test_reset_and_correct_position_apply(robot: Launch) -> None:
    cov = [[0.01, 0, 0], [0, 0.01, 0], [0, 0, 0.001]]
    run = drive(robot, f"ResetPos [1.0, 2.0, 0.5], {json.dumps(cov)}", "GetEstPos")
    pose = run.steps[1].replies[0]
    assert (pose["x"], pose["y"], pose["theta"]) == (1.0, 2.0, 0.5)  # at rest: HOLD is still
    assert pose["cov"] == cov
    gain = [[0.5, 0, 0], [0, 0.5, 0], [0, 0, 0.5]]
    run = drive(robot, f"CorrectPos [0.2, -0.2, 0.1], {json.dumps(gain)}", "GetEstPos")
    pose = run.steps[1].replies[0]
    assert (pose["x"], pose["y"], pose["theta"]) == pytest.approx((1.1, 1.9, 0.55), abs=1e-12)
    assert np.allclose(pose["cov"], np.array(cov) * 0.5, rtol=1e-12, atol=1e-15)


GARBAGE = [
    "",
    "jump 3",
    "m two",
    "m 1, 2, 3, 4",
    "m nan",
    "m 1e400",
    "t 90, -5",
    "m 1000",
    "ResetPos [1, 2], [[1, 0], [0, 1]]",
    "CorrectPos [0, 0, 0], [[1, 2, 3]]",
    "m " + "1" * 600,
    "\x00\x01",
]


def _settings(launch: Launch) -> list[dict[str, object]]:
    """The move and turn parameters kept from the last commands (`m 0` and `t 0` keep v, a)."""
    return [reply for step in drive(launch, "m 0 & t 0").steps for reply in step.replies]


def test_garbage_is_refused_and_changes_nothing(robot: Launch) -> None:
    drive(robot, "m 0, 0.35, 0.25 & t 0, 20, 40")
    settings, before = _settings(robot), _estimate(robot)
    with Node("garbage", "r1", peer_options(connect=(robot.hub,))) as node:
        for _ in range(100):  # a new session finds its route to the queryable a moment late
            if node.get(node.keys.cmd, b"GetEstSpeed", 1.0):
                break
            time.sleep(0.05)
        for text in GARBAGE:
            replies = node.get(node.keys.cmd, text.encode("utf-8", "surrogateescape"), 2.0)
            assert len(replies) == 1, f"no reply to {text!r}"
            reply = json.loads(replies[0])
            assert reply["ok"] is False, text
            assert reply["error"], text
    assert _estimate(robot) == before
    assert _settings(robot) == settings
    assert robot.failed() == {}
