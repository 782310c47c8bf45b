"""The clock's pace (ronde.pace): when sim time is due on the wall clock at a speed, and
what `sim/control`'s pause, resume and speed do to it; requests that are wrong are refused,
naming the field, and change nothing."""

from __future__ import annotations

import math

import pytest

from ronde import wire
from ronde.pace import Pace


def _ask(pace: Pace, request: dict[str, object], t: float, wall: float) -> wire.SimPace:
    payload = wire.encode(wire.SimControl(**request))  # type: ignore[arg-type]
    return wire.decode(pace.ask(payload, t, wall), wire.SimPace)


def test_an_unpaced_clock_is_always_due() -> None:
    pace = Pace("lockstep")
    assert pace.wait(100.0, 0.0) == 0.0


def test_a_paced_clock_is_due_at_its_speed_from_its_start() -> None:
    pace = Pace("realtime", 2.0)
    pace.start(10.0, 100.0)
    assert pace.wait(12.0, 100.0) == pytest.approx(1.0)  # 2 sim s at 2x: 1 wall s
    assert pace.wait(12.0, 100.5) == pytest.approx(0.5)
    assert pace.wait(12.0, 101.5) == 0.0  # late: due now, no catching up owed


def test_a_paused_clock_waits_and_resumes_where_it_stopped() -> None:
    pace = Pace("lockstep", 1.0)
    pace.start(0.0, 0.0)
    paused = _ask(pace, {"op": "pause"}, 5.0, 5.0)
    assert paused.ok and paused.paused and paused.t == 5.0
    assert pace.wait(5.08, 50.0) == math.inf
    resumed = _ask(pace, {"op": "resume"}, 5.0, 60.0)
    assert resumed.ok and not resumed.paused
    assert pace.wait(6.0, 60.0) == pytest.approx(1.0)  # from the resume on: no jump


def test_a_new_speed_takes_effect_from_the_time_it_is_set() -> None:
    pace = Pace("lockstep")
    assert pace.wait(7.0, 3.0) == 0.0
    answer = _ask(pace, {"op": "speed", "speed": 4.0}, 7.0, 3.0)
    assert answer.ok and answer.speed == 4.0 and answer.pacing == "lockstep"
    assert pace.wait(9.0, 3.0) == pytest.approx(0.5)
    assert _ask(pace, {"op": "speed", "speed": 0.0}, 9.0, 3.5).speed == 0.0
    assert pace.wait(1000.0, 3.5) == 0.0


def test_status_changes_nothing() -> None:
    pace = Pace("replay", 3.0)
    answer = _ask(pace, {"op": "status"}, 1.0, 1.0)
    assert (answer.ok, answer.pacing, answer.paused, answer.speed) == (True, "replay", False, 3.0)


@pytest.mark.parametrize(
    ("payload", "error"),
    [
        (b'{"v": 1, "op": "faster"}', "SimControl.op: 'faster'"),
        (b'{"v": 1, "op": "speed"}', "SimControl.speed: missing"),
        (b'{"v": 1, "op": "speed", "speed": -1}', "`$.speed`"),
        (b'{"v": 1, "op": "speed", "speed": 1e9}', "`$.speed`"),
        (b"not json", "SimControl"),
    ],
)
def test_a_wrong_request_is_refused_naming_the_field_and_changes_nothing(
    payload: bytes, error: str
) -> None:
    pace = Pace("lockstep", 2.0)
    answer = wire.decode(pace.ask(payload, 1.0, 1.0), wire.SimPace)
    assert not answer.ok and answer.error is not None and error in answer.error
    assert (pace.speed, pace.paused) == (2.0, False)


def test_a_realtime_clock_refuses_to_go_unpaced() -> None:
    pace = Pace("realtime", 1.0)
    answer = _ask(pace, {"op": "speed", "speed": 0.0}, 1.0, 1.0)
    assert not answer.ok and "waits for nobody" in str(answer.error)
    assert pace.speed == 1.0
