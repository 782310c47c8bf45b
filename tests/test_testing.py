"""`ronde.testing`'s `fly` fixture: a mission flown from Python by real processes, its
verdicts and report to assert on; refusals before anything flies."""

from __future__ import annotations

import json

import pytest

from ronde.diagnostics import InvalidInput
from ronde.missions.planner import Infeasible
from ronde.testing import Fly


def test_fly_flies_a_mission_from_the_demo_dock_and_marks_the_test(
    fly: Fly, request: pytest.FixtureRequest
) -> None:
    assert request.node.get_closest_marker("processes") is not None  # not marked here
    flight = fly("be at dock during +0s-+1s")
    assert flight.success, flight
    verdict = flight.verdict("t1")
    assert verdict.success and verdict.numbers["max_distance"] < 0.05
    report = json.loads((flight.out / "report.json").read_text())
    assert report == flight.report
    assert report["robots"]["r1"]["start"] == "dock"
    assert (flight.out / "run.mcap").is_file() and (flight.out / "run.png").is_file()
    with pytest.raises(KeyError, match="r1 has no task 't2': its tasks are t1"):
        flight.verdict("t2")


def test_fly_refuses_before_anything_flies(fly: Fly) -> None:
    with pytest.raises(Infeasible, match="office-4 cannot be reached before 00:00:20"):
        fly("be at office-4 during 00:00:20-00:00:50", start="corridor-1")
    with pytest.raises(InvalidInput, match=r"r1\.mission:2:7: unknown place 'dok'"):
        fly("be at dock during +0s-+1s\nbe at dok during +1s-+2s")
    with pytest.raises(
        InvalidInput, match=r"world\.yaml:1:17: \[0\]\.door: unknown door 'd-nowhere'"
    ):
        fly("be at dock during +0s-+1s", world="- {at: 1, door: d-nowhere, open: false}")
    with pytest.raises(InvalidInput, match="start: no place 'nowhere' in lifia-lab"):
        fly("be at dock during +0s-+1s", start="nowhere")
