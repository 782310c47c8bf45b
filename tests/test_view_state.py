"""What `ronde view` folds from the traffic (ronde.view.state): the building as the page
draws it, sonar echoes placed from the estimate, task status and the places it colours, the
doors as the events leave them, the event log, and a new run when the clock goes back;
garbage on a key is ignored."""

from __future__ import annotations

import math

import pytest

from ronde import wire
from ronde.demo import DEMO_BUILDING
from ronde.places.load import load_network
from ronde.robot import RobotConfig
from ronde.view.state import LOG_KEPT, View, building, echoes, task_status

KEY = "ronde/r1/"
COV = [[0.04, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.001]]


def _pose(t: float, x: float, y: float, theta: float = 0.0) -> wire.Pose:
    return wire.Pose(
        t=t, x=x, y=y, theta=theta, cov=COV, v_s=0.0, v_theta=0.0, move_state="i", turn_state="i"
    )


def _goal(t: float, task: str, goal: str, status: str, verdict: str | None = None) -> bytes:
    detail = {"goal": goal, "kind": "hold", "status": status}
    if verdict is not None:
        detail["verdict"] = verdict
    return wire.encode(wire.SupervisorEvent(t=t, kind="goal", task=task, detail=detail))


def _plan() -> bytes:
    subgoals = [
        wire.PlannedSubgoal(task="t1", kind="route", places=["dock", "corridor-4"], start=0, end=9),
        wire.PlannedSubgoal(task="t1", kind="hold", places=["corridor-4"], start=9, end=20),
        wire.PlannedSubgoal(
            task="t2", kind="visit", places=["office-1", "office-2"], start=20, end=40
        ),
    ]
    plan = wire.MissionPlan(
        t=0.0, start_place="dock", distance=9.0, duration=40.0, subgoals=subgoals
    )
    return wire.encode(plan)


@pytest.fixture
def view() -> View:
    view = View()
    view.described(load_network(DEMO_BUILDING))
    return view


def test_the_building_is_drawn_with_its_walls_doors_places_routes_and_beacons() -> None:
    network = load_network(DEMO_BUILDING)
    drawn = building(network)
    assert len(drawn["walls"]) == len(network.walls)
    assert set(drawn["doors"]) == {"d-robotics", "d-vision"}
    dock = network.places["dock"]
    assert drawn["places"]["dock"] == {"x": dock.x, "y": dock.y, "radius": dock.radius}
    assert len(drawn["routes"]) == len(network.routes)
    assert len(drawn["beacons"]) == len(network.beacons)


def test_an_echo_lies_along_its_sonar_s_bearing_from_the_estimated_pose() -> None:
    mounts = RobotConfig().sonars
    front = mounts[0]  # facing ahead, at the body's front
    assert (front.y, front.theta) == (0.0, 0.0)
    found = echoes(
        _pose(1.0, 1.0, 2.0, math.pi / 2),
        [
            wire.SonarRange(t=1.0, sensor=0, range=1.5),
            wire.SonarRange(t=1.0, sensor=1, range=None),  # heard nothing: no echo
            wire.SonarRange(t=1.0, sensor=99, range=1.0),  # no such sonar
        ],
        mounts,
    )
    assert found == [pytest.approx([1.0, 2.0 + front.x + 1.5])]


@pytest.mark.parametrize(
    ("goals", "cancelled", "status"),
    [
        ({}, False, "planned"),
        ({"g1": {"status": "committed"}}, False, "planned"),
        ({"g1": {"status": "dispatched"}, "g2": {"status": "formulated"}}, False, "active"),
        ({"g1": {"status": "evaluated", "verdict": "done"}}, False, "done"),
        (
            {"g1": {"status": "evaluated", "verdict": "done"}, "g2": {"status": "finished"}},
            False,
            "active",
        ),
        ({"g1": {"status": "evaluated", "verdict": "failed"}}, False, "failed"),
        ({"g1": {"status": "dispatched"}}, True, "failed"),
    ],
)
def test_a_task_s_status_follows_its_goals(
    goals: dict[str, dict[str, str]], cancelled: bool, status: str
) -> None:
    assert task_status(goals, cancelled) == status


def test_the_places_a_task_concerns_take_its_status(view: View) -> None:
    view.take(KEY + "supervisor/plan", _plan())
    shown = view.snapshot()["robots"]["r1"]
    assert shown["tasks"] == {"t1": "planned", "t2": "planned"}
    assert shown["places"] == {  # a route colours where it leads, not where it starts
        "corridor-4": "planned",
        "office-1": "planned",
        "office-2": "planned",
    }
    view.take(KEY + "supervisor/events", _goal(10.0, "t1", "g1", "dispatched"))
    view.take(KEY + "supervisor/events", _goal(20.0, "t1", "g1", "evaluated", "done"))
    view.take(KEY + "supervisor/events", _goal(21.0, "t2", "g2", "dispatched"))
    places = view.snapshot()["robots"]["r1"]["places"]
    assert places == {"corridor-4": "done", "office-1": "active", "office-2": "active"}


def test_the_robot_s_poses_and_its_sonar_report_are_what_the_page_draws(view: View) -> None:
    view.take(KEY + "sim/clock", wire.encode(wire.Clock(t=2.4, tick=30, dt=0.08)))
    view.take(KEY + "vehicle/pose", wire.encode(_pose(2.4, 3.0, 4.0)))
    view.take(KEY + "sim/truth", wire.encode(wire.Truth(t=2.4, x=3.1, y=4.0, theta=0.1)))
    ranges = [wire.SonarRange(t=2.4, sensor=0, range=1.0)]
    view.take(KEY + "sim/sonar", wire.encode(wire.SonarBatch(t=2.4, ranges=ranges)))
    shown = view.snapshot()["robots"]["r1"]
    assert shown["t"] == 2.4
    assert (shown["pose"]["x"], shown["pose"]["y"]) == (3.0, 4.0)
    major, minor, angle = shown["pose"]["ellipse"]  # 2 sigma: 2 * 2 * 0.2 m along x
    assert (major, minor, angle) == pytest.approx((0.8, 0.4, 0.0))
    assert shown["truth"] == {"x": 3.1, "y": 4.0, "theta": 0.1}
    assert len(shown["echoes"]) == 1


def test_a_door_the_run_closes_before_its_building_is_known_is_drawn_closed() -> None:
    view = View()
    closed = wire.SimEvent(t=3.0, kind="door", detail={"door": "d-vision", "open": False})
    view.take(KEY + "sim/events", wire.encode(closed))
    assert view.unbuilt == {"r1"}  # the building is to be asked
    view.described(load_network(DEMO_BUILDING))
    assert view.snapshot()["doors"] == {"d-robotics": True, "d-vision": False}
    assert not view.unbuilt


def test_the_log_tells_events_and_only_the_goal_changes_a_user_acts_on(view: View) -> None:
    view.take(KEY + "supervisor/events", _goal(1.0, "t1", "g1", "formulated"))
    view.take(KEY + "supervisor/events", _goal(2.0, "t1", "g1", "dispatched"))
    alarm = wire.Alarm(t=5.0, event="intruder", region="east-wing", x=22.0, y=8.6)
    view.take(KEY + "supervisor/alarms", wire.encode(alarm))
    lines = view.lines_since(0)
    assert [line["seq"] for line in lines] == [0, 1]
    assert "dispatched" in lines[0]["text"]
    assert lines[1]["text"].startswith("ALARM intruder in east-wing")
    assert (lines[1]["robot"], lines[1]["node"], lines[1]["t"]) == ("r1", "supervisor", 5.0)
    assert view.lines_since(2) == []


def test_the_log_keeps_its_latest_lines(view: View) -> None:
    for i in range(LOG_KEPT + 10):
        event = wire.SimEvent(t=float(i), kind="collision", detail={"with": "wall", "x": 0, "y": 0})
        view.take(KEY + "sim/events", wire.encode(event))
    assert len(view.log) == LOG_KEPT and view.log[0]["seq"] == 10


def test_a_clock_that_goes_back_is_a_new_run(view: View) -> None:
    view.take(KEY + "supervisor/plan", _plan())
    view.take(KEY + "sim/clock", wire.encode(wire.Clock(t=20.0, tick=250, dt=0.08)))
    view.unbuilt.clear()
    view.take(KEY + "sim/clock", wire.encode(wire.Clock(t=0.08, tick=1, dt=0.08)))
    shown = view.snapshot()["robots"]["r1"]
    assert shown["t"] == 0.08 and shown["tasks"] == {}
    assert view.unbuilt == {"r1"}  # its building asked again


@pytest.mark.parametrize(
    ("key", "payload"),
    [
        (KEY + "vehicle/pose", b"not json"),
        (KEY + "vehicle/pose", b'{"v": 1, "t": -1}'),
        (KEY + "sim/clock", b"[]"),
        ("ronde/bad name/sim/clock", wire.encode(wire.Clock(t=1.0, tick=1, dt=0.08))),
        ("elsewhere/r1/sim/clock", wire.encode(wire.Clock(t=1.0, tick=1, dt=0.08))),
    ],
)
def test_garbage_is_ignored(view: View, key: str, payload: bytes) -> None:
    before = view.snapshot()
    view.take(key, payload)
    assert view.snapshot() == before and view.log == []
