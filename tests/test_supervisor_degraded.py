"""The supervisor without perception: the watch on perception (pure, sim time), the core's
wider margins, and a run whose perception is SIGKILLed: the supervisor says it is degraded
on its events and in its mission status."""

from __future__ import annotations

import json
import os
import signal
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from test_supervisor_core import RING, SCRIPTED, TWO_VISITS, observe, run, supervisor

from ronde import wire
from ronde.bus import open_session, peer_options
from ronde.demo import DEMO_BUILDING
from ronde.launch import Launch
from ronde.places.graph import build_graph
from ronde.supervisor.behaviours import Behaviour, Observation, Status
from ronde.supervisor.behaviours.factory import Behaviours, DispatchRequest
from ronde.supervisor.behaviours.hold import Hold
from ronde.supervisor.behaviours.route_legs import RouteLegs
from ronde.supervisor.degraded import DEGRADED_AFTER, DEGRADED_MARGIN, PerceptionWatch, corrected


def test_a_shrinking_pose_covariance_is_a_correction_and_odometry_never_shrinks_it() -> None:
    wide = [[0.04, 0.0, 0.0], [0.0, 0.04, 0.0], [0.0, 0.0, 0.01]]
    narrow = [[0.01, 0.0, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.01]]
    assert corrected(wide, narrow) and not corrected(narrow, wide)
    assert not corrected(narrow, narrow)
    p = np.array([[0.02, 0.0, 0.0], [0.0, 0.02, -0.01], [0.0, -0.01, 0.01]])
    d, theta = 0.5, 0.0  # a step along heading theta: x and y move by d (cos, sin) theta
    f = np.array([[1.0, 0.0, -d * np.sin(theta)], [0.0, 1.0, d * np.cos(theta)], [0, 0, 1.0]])
    predicted = f @ p @ f.T + np.diag([1e-6, 1e-6, 1e-7])
    assert np.trace(predicted[:2, :2]) < np.trace(p[:2, :2])  # the position's trace can fall
    assert not corrected(p.tolist(), predicted.tolist())


def test_perception_silent_for_a_while_degrades_and_heard_again_recovers() -> None:
    watch = PerceptionWatch()
    assert watch.update(100.0) is None and not watch.degraded  # never heard: nothing lost
    watch.hear(5.0)
    assert watch.due() == 5.0 + DEGRADED_AFTER
    assert watch.update(5.0 + DEGRADED_AFTER - 0.1) is None
    assert watch.update(5.0 + DEGRADED_AFTER) == "degraded" and watch.degraded
    assert watch.margin == DEGRADED_MARGIN and watch.due() is None
    assert watch.update(30.0) is None
    watch.hear(31.0)
    assert watch.update(31.0) == "recovered" and watch.margin == 0.0


def test_a_degraded_core_says_so_and_dispatches_with_wider_margins() -> None:
    requests: list[DispatchRequest] = []

    def recording(request: DispatchRequest) -> Behaviour | None:
        requests.append(request)
        return SCRIPTED(request)

    core = supervisor(TWO_VISITS, factory=recording)
    core.hear_perception(0.0)
    events = [e for _, out in run(core, 100.0) for e in out.events]
    assert core.degraded
    degraded = [(e.t, e.detail) for e in events if e.kind == "degraded"]
    assert degraded == [(DEGRADED_AFTER, {"heard": 0.0, "margin": DEGRADED_MARGIN})]
    margins = [(request.goal, request.margin) for request in requests]
    assert margins == [("g1", 0.0), ("g2", DEGRADED_MARGIN), ("g3", DEGRADED_MARGIN)]
    core.hear_perception(100.0)
    out = core.step(observe(100.5))
    assert [e.kind for e in out.events][:1] == ["recovered"] and not core.degraded


def test_the_default_behaviours_widen_their_arrival_margins_by_the_requests() -> None:
    factory = Behaviours(RING, build_graph(RING))
    hold = factory(DispatchRequest("g3", "t1", "hold", ("c",), 90.0, 120.0, DEGRADED_MARGIN))
    assert isinstance(hold, Hold) and hold.radius == RING.places["c"].radius + DEGRADED_MARGIN
    short = Observation(20.0, 9.7, 0.0, 0.0, 0.0, 0.0, "HOLD", "HOLD")  # 0.3 m short of b
    for margin, status in ((0.0, Status.running), (0.25, Status.done)):
        route = factory(DispatchRequest("g1", "t1", "route", ("b",), 0.0, 20.0, margin))
        assert isinstance(route, RouteLegs)
        route.step(short)
        assert route.status is status, (margin, route.reason)


MISSION = "be at corridor-4 during 00:01:00-00:01:30\nbe at corridor-1 during 00:04:00-00:04:30\n"


def _status(session: Any) -> dict:
    for reply in session.get(wire.Keys("r1").mission, payload=b"status", timeout=5.0):
        if reply.ok is not None:
            return json.loads(reply.ok.payload.to_bytes())
    return {}


@pytest.mark.processes
@pytest.mark.timeout(180)
def test_a_supervisor_whose_perception_was_killed_says_it_is_degraded(tmp_path: Path) -> None:
    mission = tmp_path / "two.mission"
    mission.write_text(MISSION)
    places = ["--places", str(DEMO_BUILDING), "--start", "corridor-2"]
    expect = ["--expect", "perception", "--expect", "supervisor", "--realtime", "4"]
    told: list[wire.SupervisorEvent] = []
    with Launch(log_dir=tmp_path / "logs") as launch:
        launch.start("sim", ["sim", *places, *expect], hub=True)
        perception = launch.start("perception", ["perception", "--places", str(DEMO_BUILDING)])
        launch.start("supervisor", ["supervisor", *places, "--mission", str(mission)])
        with open_session(peer_options(connect=(launch.hub,))) as session:
            session.declare_subscriber(
                wire.Keys("r1").supervisor_events,
                lambda s: told.append(wire.decode(s.payload.to_bytes(), wire.SupervisorEvent)),
            )
            deadline = time.monotonic() + 60.0
            while (status := _status(session)).get("t", 0.0) < 30.0:
                assert time.monotonic() < deadline
                time.sleep(0.2)
            assert status["degraded"] is False  # perception corrects the estimate
            os.kill(perception.pid, signal.SIGKILL)
            killed = status["t"]
            while not (status := _status(session)).get("degraded"):
                assert time.monotonic() < deadline
                time.sleep(0.2)
            assert killed + DEGRADED_AFTER <= status["t"] <= killed + DEGRADED_AFTER + 10.0
    degraded = [e for e in told if e.kind == "degraded"]
    assert len(degraded) == 1 and degraded[0].detail["margin"] == DEGRADED_MARGIN
    assert not [e for e in told if e.kind == "recovered"]
