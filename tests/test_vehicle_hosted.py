"""The hosted vehicle: members' commands taken at their boundary, in a fixed order, and pose
commands applied to the estimate they were computed against."""

from __future__ import annotations

import json

import numpy as np

from ronde import wire
from ronde.vehicle.core import VehicleCore
from ronde.vehicle.hosted import HostedVehicle

TICK = 0.08
COV = [[0.01, 0.0, 0.0], [0.0, 0.02, 0.001], [0.0, 0.001, 0.003]]
RESET = f"ResetPos [1.0, 2.0, 0.5], {json.dumps(COV)}"


def _encoders(tick: int) -> wire.Encoders:
    """A robot moving on an arc: the right wheel faster."""
    return wire.Encoders(t=tick * TICK, left=37 * tick, right=45 * tick + tick * tick // 7)


def _vehicle() -> HostedVehicle:
    vehicle = HostedVehicle(VehicleCore())
    vehicle.command(RESET)
    return vehicle


def _run(vehicle: HostedVehicle, ticks: range) -> list[wire.Pose]:
    return [vehicle.step(tick, _encoders(tick))[1] for tick in ticks]


def _correction(pose: wire.Pose | None) -> str:
    """A CorrectPos as perception computes it against this estimate: K = C (C + R)^-1."""
    assert pose is not None
    C = np.array(pose.cov)
    K = C @ np.linalg.inv(C + np.diag([0.004, 0.004, 0.001]))
    return f"CorrectPos [0.05, -0.02, 0.01], {json.dumps(K.tolist())}"


def test_a_correction_taken_late_is_the_one_taken_at_once() -> None:
    at_once, late = _vehicle(), _vehicle()
    _run(at_once, range(0, 11))
    _run(late, range(0, 11))
    at_once.schedule("perception", 10, 1, [_correction(at_once.pose(10))])
    late.schedule("perception", 10, 3, [_correction(late.pose(10))])
    first = _run(at_once, range(11, 20))
    second = _run(late, range(11, 20))
    assert first[0] != second[0]  # the late one took it two cycles later
    assert first[3:] == second[3:]  # and is the same from its boundary on, bit for bit
    assert [late.pose(t) for t in (11, 12)] == first[:2]  # its history, corrected
    replies = at_once.take_replies("perception")
    assert replies[0].ok and replies == late.take_replies("perception")


def test_a_reset_taken_late_counts_from_its_tick() -> None:
    at_once, late = HostedVehicle(VehicleCore()), HostedVehicle(VehicleCore())
    for vehicle, lag in ((at_once, 1), (late, 2)):
        _run(vehicle, range(0, 5))
        vehicle.schedule("supervisor", 4, lag, [RESET])
    assert _run(at_once, range(5, 12))[2:] == _run(late, range(5, 12))[2:]
    reply = late.take_replies("supervisor")[0]
    assert reply.ok and (reply.x, reply.y, reply.theta) == (1.0, 2.0, 0.5)


def test_corrections_of_one_acknowledgement_taken_late_are_those_taken_one_by_one() -> None:
    together, one_by_one = _vehicle(), _vehicle()
    _run(together, range(0, 11))
    _run(one_by_one, range(0, 11))
    refused = "CorrectPos [1, 1, 1], [[2, 0, 0], [0, 2, 0], [0, 0, 2]]"
    texts = [_correction(together.pose(10)), refused, _correction(together.pose(10))]
    together.schedule("perception", 10, 3, texts)
    # a question between two corrections: each correction goes back and runs forward alone
    between = [texts[0], "GetEstSpeed", texts[1], "GetEstSpeed", texts[2]]
    one_by_one.schedule("perception", 10, 3, between)
    assert _run(together, range(11, 16)) == _run(one_by_one, range(11, 16))
    nine = together.pose(9)  # later, the estimate of tick 9 moved: run through them again
    assert nine is not None
    moved = f"ResetPos [{nine.x + 0.1}, {nine.y}, {nine.theta}]"
    for vehicle in (together, one_by_one):
        vehicle.schedule("supervisor", 9, 8, [moved])
    assert _run(together, range(16, 20)) == _run(one_by_one, range(16, 20))
    assert [together.pose(t) for t in range(9, 20)] == [one_by_one.pose(t) for t in range(9, 20)]
    replies = together.take_replies("perception")
    assert [r.ok for r in replies] == [True, False, True]
    alone = [r for r in one_by_one.take_replies("perception") if r.command != "GetEstSpeed"]
    assert replies == alone


def test_commands_of_a_boundary_apply_by_tick_member_and_order_not_arrival() -> None:
    poses = []
    for order in ((0, 1, 2), (2, 1, 0), (1, 2, 0)):
        vehicle = _vehicle()
        _run(vehicle, range(0, 8))
        sends = [  # three acknowledgements, each with its commands in order
            ("supervisor", 7, 1, ["m 0.5, 0.2", "m, 0.4"]),
            ("perception", 6, 2, [_correction(vehicle.pose(6))]),
            ("driver", 7, 1, ["t 10"]),
        ]
        for index in order:
            vehicle.schedule(*sends[index])
        poses.append(_run(vehicle, range(8, 12)))
    assert poses[0] == poses[1] == poses[2]


def test_a_motion_command_acts_from_its_boundary() -> None:
    vehicle = _vehicle()
    _run(vehicle, range(0, 3))
    vehicle.schedule("supervisor", 2, 2, ["m 1, 0.3, 0.3"])
    poses = _run(vehicle, range(3, 6))
    assert [p.move_state for p in poses] != ["HOLD"] * 3
    assert poses[0].move_state == "HOLD"
    reply = vehicle.take_replies("supervisor")
    assert reply == [wire.Reply(ok=True, command="move", d=1.0, speed=0.3, accel=0.3)]


def test_replies_come_in_the_order_of_the_commands_refusals_too() -> None:
    vehicle = _vehicle()
    _run(vehicle, range(0, 3))
    vehicle.schedule(
        "driver", 2, 1, ["m two", "stop", "CorrectPos [0, 0, 0], [[1, 2, 3]]", "GetEstSpeed"]
    )
    _run(vehicle, range(3, 4))
    replies = vehicle.take_replies("driver")
    assert [r.ok for r in replies] == [False, True, False, True]
    assert "not a number" in (replies[0].error or "")
    assert vehicle.take_replies("driver") == []


def test_a_refused_correction_changes_nothing() -> None:
    refused, untouched = _vehicle(), _vehicle()
    for vehicle in (refused, untouched):
        _run(vehicle, range(0, 6))
    refused.schedule(
        "perception", 5, 3, ["CorrectPos [1, 1, 1], [[2, 0, 0], [0, 2, 0], [0, 0, 2]]"]
    )
    assert _run(refused, range(6, 12)) == _run(untouched, range(6, 12))
    assert "positive definite" in (refused.take_replies("perception")[0].error or "")


def test_an_outside_command_applies_at_once() -> None:
    vehicle = _vehicle()
    _run(vehicle, range(0, 4))
    reply = vehicle.command("GetEstPos")
    assert reply.ok and reply.x == vehicle.pose(3).x  # type: ignore[union-attr]
    assert vehicle.command("m 2").d == 2.0
    assert not vehicle.command("fly").ok
    assert _run(vehicle, range(4, 6))[-1].move_state != "HOLD"
