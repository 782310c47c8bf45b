"""Verdicts judged on ground truth: be-at, survey and signal tasks."""

from __future__ import annotations

import msgspec

from ronde.missions.taskfile import parse_mission
from ronde.places.model import PlaceNetwork
from ronde.scoring import Verdict, judge
from ronde.wire import Alarm, SimEvent, Truth

NETWORK = msgspec.convert(
    dict(
        name="strip",
        places={
            "a": {"x": 0.0, "y": 0.0, "radius": 0.5},
            "b": {"x": 10.0, "y": 0.0, "radius": 0.5},
            "c": {"x": 20.0, "y": 0.0, "radius": 0.5},
        },
        routes=[{"from": "a", "to": "b"}, {"from": "b", "to": "c"}],
        regions={"east": ["b", "c"]},
    ),
    PlaceNetwork,
)


def _truths(path: list[tuple[float, float, float]]) -> list[Truth]:
    return [Truth(t=t, x=x, y=y, theta=0.0) for t, x, y in path]


def _one(
    text: str, truths: list[Truth], events: list[SimEvent] = (), alarms: list[Alarm] = ()
) -> Verdict:
    mission = parse_mission(text)
    return judge(NETWORK, mission, truths, list(events), list(alarms))[0]


def test_be_at_holds_for_the_whole_window() -> None:
    inside = _truths([(t, 10.1, 0.0) for t in range(0, 31)])
    verdict = _one("be at b during 00:00:10-00:00:20", inside)
    assert verdict.success and "at most 0.10 m" in verdict.detail


def test_be_at_fails_when_it_leaves_the_radius() -> None:
    path = _truths([(t, 10.0 if t != 15 else 11.0, 0.0) for t in range(0, 31)])
    verdict = _one("be at b during 00:00:10-00:00:20", path)
    assert not verdict.success and "outside b's 0.5 m from 00:00:15" in verdict.detail


def test_be_at_fails_when_the_run_ends_early() -> None:
    verdict = _one("be at b during 00:00:10-00:00:20", _truths([(0, 10, 0), (12, 10, 0)]))
    assert not verdict.success and "ended before" in verdict.detail


def test_survey_needs_every_place_within_the_window() -> None:
    path = _truths([(5, 10.0, 0.0), (40, 20.2, 0.0)])
    assert _one("survey east during 00:00:00-00:01:00", path).success
    late = _one("survey east during 00:00:00-00:00:30", path)
    assert not late.success and "not visited within the window: c" in late.detail


def _intruder(t: float, x: float) -> SimEvent:
    detail = {"name": "i1", "x": x, "y": 0.0, "state": "move", "heard": True}
    return SimEvent(t=t, kind="intruder", detail=detail)


def test_signal_within_two_seconds_succeeds() -> None:
    events = [_intruder(t, -10 + t) for t in range(0, 30)]  # enters east's area at t ~ 18.5
    alarm = Alarm(t=20.0, event="intruder", region="east", x=9.0, y=0.0)
    verdict = _one("signal intruder within east during 00:00:00-00:01:00", [], events, [alarm])
    assert verdict.success and "i1 signalled 1.00 s after first heard" in verdict.detail


def test_signal_too_late_or_false_alarm_fails() -> None:
    events = [_intruder(t, -10 + t) for t in range(0, 30)]
    late = Alarm(t=24.0, event="intruder", region="east", x=9.0, y=0.0)
    verdict = _one("signal intruder within east during 00:00:00-00:01:00", [], events, [late])
    assert not verdict.success and "not signalled within 2 s: i1" in verdict.detail
    false = Alarm(t=5.0, event="intruder", region="east", x=9.0, y=0.0)
    verdict = _one("signal intruder within east during 00:00:00-00:01:00", [], [], [false])
    assert not verdict.success and "1 false alarm(s), first at 00:00:05" in verdict.detail


def test_signal_with_no_intruder_and_no_alarm_succeeds() -> None:
    verdict = _one("signal intruder within east during 00:00:00-00:01:00", [], [], [])
    assert verdict.success and "no intruder heard in east" in verdict.detail


def test_an_intruder_never_heard_need_not_be_signalled() -> None:
    events = [_intruder(t, -10 + t) for t in range(0, 30)]
    unheard = [SimEvent(t=e.t, kind=e.kind, detail={**e.detail, "heard": False}) for e in events]
    verdict = _one("signal intruder within east during 00:00:00-00:01:00", [], unheard, [])
    assert verdict.success and "i1 never heard" in verdict.detail


def test_the_delay_counts_from_the_first_echo_inside_the_region() -> None:
    events = [_intruder(t, -10 + t) for t in range(0, 30)]
    late_echo = [
        SimEvent(t=e.t, kind=e.kind, detail={**e.detail, "heard": e.t >= 22}) for e in events
    ]
    alarm = Alarm(t=23.0, event="intruder", region="east", x=12.0, y=0.0)
    verdict = _one("signal intruder within east during 00:00:00-00:01:00", [], late_echo, [alarm])
    assert verdict.success and "1.00 s after first heard" in verdict.detail


def test_a_cancelled_task_fails_whatever_the_truth_says() -> None:
    mission = parse_mission(
        "be at b during 00:00:10-00:00:20\nsignal intruder within east during 00:00:00-00:01:00\n"
    )
    inside = _truths([(t, 10.1, 0.0) for t in range(0, 61)])
    kept, cancelled = judge(NETWORK, mission, inside, [], [], cancelled={"t2": 12.0})
    assert kept.success
    assert (cancelled.success, cancelled.detail) == (False, "cancelled at 00:00:12")
