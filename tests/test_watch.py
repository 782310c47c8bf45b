"""`ronde watch`'s reading of the traffic: one line per event, high-rate topics folded into
a status line per robot, a raw line for what is no ronde message, JSON lines, filters."""

from __future__ import annotations

import json

import pytest

from ronde import wire
from ronde.watch import Filter, Key, Palette, Status, event_line, folded, json_line, read


def _line(key: str, message: wire.Message | bytes) -> str | None:
    payload = message if isinstance(message, bytes) else wire.encode(message)
    line = event_line(read(key, payload), Palette())
    return None if line is None else line.plain


@pytest.mark.parametrize(
    ("key", "message", "said"),
    [
        (
            "ronde/r1/supervisor/events",
            wire.SupervisorEvent(
                t=15.04,
                kind="goal",
                task="t1",
                detail={"goal": "g1", "kind": "route", "status": "evaluated", "verdict": "done"},
            ),
            "00:00:15.0 r1     supervisor/events    goal g1 route (t1): evaluated  verdict=done",
        ),
        (
            "ronde/r1/supervisor/events",
            wire.SupervisorEvent(t=22.0, kind="mission-finished"),
            "00:00:22.0 r1     supervisor/events    mission finished",
        ),
        (
            "ronde/r1/supervisor/events",
            wire.SupervisorEvent(
                t=61.5, kind="route-cost", detail={"from": "c-3", "to": "c-4", "cost": 10.0}
            ),
            "00:01:01.5 r1     supervisor/events    route c-3→c-4 cost ×10",
        ),
        (
            "ronde/r1/supervisor/alarms",
            wire.Alarm(t=3725.0, event="intruder", region="east-wing", x=25.0, y=3.125),
            "01:02:05.0 r1     supervisor/alarms    ALARM intruder in east-wing at (25.00, 3.12)",
        ),
        (
            "ronde/r2/perception/events",
            wire.PerceptionEvent(t=1.0, kind="intruder", x=1.0, y=2.0, detail={"track": 3}),
            "00:00:01.0 r2     perception/events    intruder at (1.00, 2.00)  track=3",
        ),
        (
            "ronde/r1/sim/events",
            wire.SimEvent(t=3.0, kind="door", detail={"door": "d-vision", "open": False}),
            "00:00:03.0 r1     sim/events           door d-vision closed",
        ),
        (
            "ronde/r1/sim/events",
            wire.SimEvent(t=4.0, kind="collision", detail={"x": 1.0, "y": 2.0, "with": "box-1"}),
            "00:00:04.0 r1     sim/events           collision with box-1 at (1.00, 2.00)",
        ),
        (
            "ronde/r1/sim/ack/supervisor",
            b'{"v": 1, "node": "supervisor", "tick": 4, "commands": ["m 1.0, 0.4", "t 90"]}',
            "           r1     sim/ack/supervisor   vehicle: m 1.0, 0.4; t 90",
        ),
    ],
)
def test_each_event_is_one_readable_line(key: str, message: wire.Message, said: str) -> None:
    assert _line(key, message) == said


def test_the_plan_is_said_in_one_line() -> None:
    plan = wire.MissionPlan(
        t=0.0,
        start_place="dock",
        distance=2.25,
        duration=22.0,
        subgoals=[
            wire.PlannedSubgoal(task="t1", kind="route", places=["dock", "c-4"], start=0, end=13),
            wire.PlannedSubgoal(task="t1", kind="hold", places=["c-4"], start=16, end=22),
        ],
    )
    assert _line("ronde/r1/supervisor/plan", plan) == (
        "00:00:00.0 r1     supervisor/plan      plan from dock: 2.2 m, done by 00:00:22.0: "
        "route dock→c-4, hold c-4"
    )


def test_high_rate_topics_make_no_line_and_fold_into_the_status_line() -> None:
    status, palette = Status(), Palette()
    samples = [
        read("ronde/r1/sim/clock", wire.encode(wire.Clock(t=19.2, tick=240, dt=0.08))),
        read("ronde/r1/sim/truth", wire.encode(wire.Truth(t=19.2, x=26.25, y=7.49, theta=3.1))),
        read(
            "ronde/r1/sim/sonar",
            wire.encode(
                wire.SonarBatch(
                    t=19.2,
                    ranges=[
                        wire.SonarRange(t=19.1, sensor=0, range=2.0),
                        wire.SonarRange(t=19.2, sensor=1, range=None),
                    ],
                )
            ),
        ),
        read("ronde/r1/sim/ack/perception", b'{"v": 1, "node": "perception", "tick": 240}'),
    ]
    for sample in samples:
        assert folded(sample)
        assert event_line(sample, palette) is None
        assert status.update(sample) is None
    intruder = wire.SimEvent(
        t=19.2, kind="intruder", detail={"name": "visitor", "x": 25, "y": 1, "state": "move"}
    )
    moving = read("ronde/r1/sim/events", wire.encode(intruder))
    assert event_line(moving, palette) is None
    status.update(moving)
    assert list(status.lines(palette)) == ["r1"]
    assert status.lines(palette)["r1"].plain == (
        "00:00:19.2 r1     tick 240 | true (26.25, 7.49) 178° | sonar 1/2 | "
        "intruder visitor (25.00, 1.00)"
    )


def test_a_robots_sim_time_going_back_is_told_as_a_new_run() -> None:
    status = Status()
    later = read("ronde/r1/sim/clock", b'{"v":1,"t":300.0,"tick":3750,"dt":0.08}')
    assert status.update(later) is None
    notice = status.update(read("ronde/r1/sim/clock", b'{"v":1,"t":0.0,"tick":0,"dt":0.08}'))
    assert notice == "sim time went back from 00:05:00.0 to 00:00:00.0: a new run"
    assert status.robots["r1"].tick == 0


@pytest.mark.parametrize(
    ("key", "payload", "said"),
    [
        (
            "ronde/r1/sim/clock",
            b"\xff\xfe garbage",
            r"           r1     sim/clock            not a Clock message (not JSON), raw: "
            r"b'\xff\xfe garbage'",
        ),
        (
            "ronde/r1/supervisor/events",
            b'{"t": "soon"}',
            "           r1     supervisor/events    not a SupervisorEvent message "
            '(SupervisorEvent: Expected `float`, got `str` - at `$.t`), raw: b\'{"t": "soon"}\'',
        ),
        (
            "elsewhere/data",
            b"\x00\x01",
            r"           -      elsewhere/data       not JSON, raw: b'\x00\x01'",
        ),
    ],
)
def test_a_payload_that_is_no_ronde_message_is_one_raw_line(
    key: str, payload: bytes, said: str
) -> None:
    sample = read(key, payload)
    assert not folded(sample)
    assert _line(key, payload) == said


def test_a_huge_raw_payload_is_cut_on_its_line() -> None:
    said = _line("ronde/r1/sim/clock", b"\xff" * 100_000)
    assert said is not None and len(said) < 250 and said.endswith("...")


def test_json_lines_carry_key_time_and_payload() -> None:
    event = wire.SupervisorEvent(t=1.5, kind="mission-finished")
    line = json.loads(json_line(read("ronde/r1/supervisor/events", wire.encode(event))))
    assert line == {
        "key": "ronde/r1/supervisor/events",
        "time": 1.5,
        "payload": {"v": 1, "t": 1.5, "kind": "mission-finished"},
    }
    garbage = json.loads(json_line(read("ronde/r1/sim/clock", b"\xff\xfe")))
    assert garbage == {
        "key": "ronde/r1/sim/clock",
        "time": None,
        "payload": None,
        "error": "not JSON",
        "bytes": 2,
        "raw": "\\xff\\xfe",
    }
    wrong = json.loads(json_line(read("ronde/r1/sim/clock", b'{"t": "soon"}')))
    assert wrong["payload"] == {"t": "soon"} and wrong["error"].startswith("Clock:")


def test_filters_admit_robots_nodes_and_topics_and_hear_no_more() -> None:
    shown = Filter(frozenset({"r1"}), frozenset({"sim", "supervisor"}), frozenset({"ack"}))
    assert shown.admits(Key.parse("ronde/r1/sim/ack/perception"))
    assert not shown.admits(Key.parse("ronde/r2/sim/ack/perception"))
    assert not shown.admits(Key.parse("ronde/r1/vehicle/ack"))
    assert not shown.admits(Key.parse("ronde/r1/sim/acks"))
    assert not shown.admits(Key.parse("elsewhere/r1/sim/ack"))
    assert shown.key_expressions() == ["ronde/r1/sim/ack/**", "ronde/r1/supervisor/ack/**"]
    assert Filter().key_expressions() == ["ronde/**"]
    assert Filter().admits(Key.parse("elsewhere"))
    assert Filter(nodes=frozenset({"sim"})).key_expressions() == ["ronde/*/sim/**"]
