"""The wire module: keys, message round trips, and refusal of bad payloads."""

from __future__ import annotations

import json

import pytest

from ronde import wire


def test_keys_follow_the_namespace_pattern() -> None:
    keys = wire.Keys("r7")
    assert keys.clock == "ronde/r7/sim/clock"
    assert keys.truth == "ronde/r7/sim/truth"
    assert keys.cmd == "ronde/r7/vehicle/cmd"
    assert keys.pose == "ronde/r7/vehicle/pose"
    assert keys.motors == "ronde/r7/vehicle/motors"
    assert keys.supervisor_events == "ronde/r7/supervisor/events"
    assert keys.alarms == "ronde/r7/supervisor/alarms"
    assert keys.ack("vehicle") == "ronde/r7/sim/ack/vehicle"


@pytest.mark.parametrize("name", ["", "r/1", "r*", "a" * 33, "r 1"])
def test_bad_robot_names_are_refused(name: str) -> None:
    with pytest.raises(wire.WireError, match="robot name"):
        wire.Keys(name)


def test_pose_has_the_contract_fields_and_a_version() -> None:
    pose = wire.Pose(
        t=1.5,
        x=1.0,
        y=2.0,
        theta=0.5,
        cov=[[1.0, 0, 0], [0, 1, 0], [0, 0, 1]],
        v_s=0.2,
        v_theta=0.0,
        move_state="MOVE",
        turn_state="HOLD",
    )
    fields = json.loads(wire.encode(pose))
    assert set(fields) >= {"v", "t", "x", "y", "theta", "cov", "v_s", "v_theta"}
    assert fields["v"] == wire.WIRE_VERSION
    assert wire.decode(wire.encode(pose), wire.Pose) == pose


def test_reply_omits_unset_values() -> None:
    assert json.loads(wire.encode(wire.Reply(ok=False, error="no"))) == {
        "v": 1,
        "ok": False,
        "error": "no",
    }


def test_supervisor_event_and_alarm_fields() -> None:
    event = json.loads(wire.encode(wire.SupervisorEvent(t=3.0, kind="goal", task="t1")))
    assert {"t", "kind", "task", "detail"} <= set(event) | {"detail"}
    alarm = json.loads(wire.encode(wire.Alarm(t=1, event="intruder", region="e", x=1, y=2)))
    assert set(alarm) == {"v", "t", "event", "region", "x", "y"}


@pytest.mark.parametrize(
    ("payload", "expected"),
    [
        (b"", "Motors"),
        (b"\xff\xfe", "Motors"),
        (b"[1, 2]", "Expected `object`"),
        (b'{"t": 0, "left": "fast", "right": 0}', "left"),
        (b'{"t": 0, "left": 1}', "right"),
        (b'{"v": 9, "t": 0, "left": 1, "right": 1}', r"Invalid value 9 - at `\$.v`"),
        (b" " * (wire.MAX_PAYLOAD + 1), "exceeds"),
    ],
)
def test_garbage_is_a_wire_error_naming_what(payload: bytes, expected: str) -> None:
    with pytest.raises(wire.WireError, match=expected):
        wire.decode(payload, wire.Motors)
