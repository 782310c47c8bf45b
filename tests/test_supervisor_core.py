"""The supervisor core: goals through the symbolic servo loop of the rule base (§2.1)."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from ronde.diagnostics import InvalidInput
from ronde.missions.planner import plan_mission
from ronde.missions.taskfile import parse_mission
from ronde.places.graph import build_graph
from ronde.places.model import Place, PlaceNetwork, Route
from ronde.supervisor.behaviours import (
    Behaviour,
    FollowRoute,
    Hold,
    Observation,
    Status,
    Survey,
)
from ronde.supervisor.behaviours.factory import BehaviourFactory, Behaviours, DispatchRequest
from ronde.supervisor.behaviours.route_legs import RouteLegs
from ronde.supervisor.core import StepOutput, SupervisorCore
from ronde.supervisor.goal import Goal
from ronde.wire import SupervisorEvent

DT = 0.5  # s between steps
LIFECYCLE = [
    "formulated",
    "selected",
    "expanded",
    "committed",
    "dispatched",
    "finished",
    "evaluated",
]

# A square of places with two ways round from a to c: by b (quicker) or by d.
RING = PlaceNetwork(
    name="ring",
    places={
        "a": Place(x=0.0, y=0.0),
        "b": Place(x=10.0, y=0.0),
        "c": Place(x=10.0, y=10.0, surveillance=["turn"]),
        "d": Place(x=0.0, y=10.0),
    },
    routes=[
        Route(from_="a", to="b", speed=0.5),
        Route(from_="b", to="c", speed=0.5),
        Route(from_="c", to="d", speed=0.4),
        Route(from_="d", to="a", speed=0.4),
    ],
    regions={"east": ["b", "c"]},
)
# The same without d: one way only.
LINE = PlaceNetwork(
    name="line",
    places={name: RING.places[name] for name in ("a", "b", "c")},
    routes=RING.routes[:2],
    regions={"east": ["b", "c"]},
)

TWO_VISITS = """\
be at c during 00:01:30-00:02:00
be at a during 00:04:00-00:04:30
"""


class Scripted(Behaviour):
    """A stand-in behaviour: done at its goal's planned end plus `late` seconds, or failed
    on `leg` at time `fail_at`."""

    name = "scripted"

    def __init__(
        self,
        request: DispatchRequest,
        late: float = 0.0,
        fail_at: float | None = None,
        leg: tuple[str, str] | None = None,
    ) -> None:
        super().__init__("running")
        self.request = request
        self.late = late
        self.fail_at = fail_at
        self.leg: tuple[str, str] | None = None
        self._leg = leg

    def update(self, obs: Observation) -> list[str]:
        if self.fail_at is not None and obs.t >= self.fail_at:
            self.status, self.reason, self.leg = Status.failed, "no progress", self._leg
        elif obs.t >= self.request.end + self.late:
            self.status, self.reason = Status.done, "done"
        return [f"cmd {self.request.goal}"]


def scripted(**scripts: dict) -> BehaviourFactory:
    """A factory of Scripted behaviours, with per-goal options; none for watches."""

    def factory(request: DispatchRequest) -> Scripted | None:
        if request.kind == "watch":
            return None
        return Scripted(request, **scripts.get(request.goal, {}))

    return factory


SCRIPTED = scripted()


def supervisor(
    tasks: str,
    network: PlaceNetwork = RING,
    factory: BehaviourFactory | None = SCRIPTED,
    rule_dirs: tuple[Path, ...] = (),
) -> SupervisorCore:
    """A supervisor of the robot at a; `factory` None for the real behaviours."""
    graph = build_graph(network)
    mission = parse_mission(tasks)
    plan = plan_mission(mission, network, graph, "a")
    return SupervisorCore(network, graph, mission, plan, rule_dirs, factory)


def observe(t: float) -> Observation:
    """The robot standing still at a, whatever it was told."""
    return Observation(t, 0.0, 0.0, 0.0, 0.0, 0.0, "HOLD", "HOLD")


def run(
    core: SupervisorCore, until: float, start: float = 0.0
) -> Iterator[tuple[float, StepOutput]]:
    """Step the core every DT from `start` up to `until`, yielding (t, output)."""
    steps = round((until - start) / DT)
    for k in range(steps + 1):
        t = start + k * DT
        yield t, core.step(observe(t))


def statuses(events: list[SupervisorEvent], goal: str) -> list[str]:
    return [e.detail["status"] for e in events if e.kind == "goal" and e.detail["goal"] == goal]


def goal(core: SupervisorCore, goal_id: str) -> Goal:
    return next(view for view in core.goals() if view.id == goal_id)


def test_a_goal_goes_through_its_whole_lifecycle_in_order() -> None:
    core = supervisor(TWO_VISITS)
    events = [e for _, out in run(core, 300.0) for e in out.events]
    assert core.finished
    assert [view.id for view in core.goals()] == [f"g{n}" for n in range(1, 7)]
    for view in core.goals():
        assert statuses(events, view.id) == LIFECYCLE
        assert view.verdict == "done"
    there, back = goal(core, "g1"), goal(core, "g4")
    assert (there.task, there.kind, there.places) == ("t1", "route", ("a", "b", "c"))
    assert (back.task, back.kind, back.places) == ("t2", "route", ("c", "b", "a"))


def test_the_first_step_reports_every_goal_formulated_in_plan_order() -> None:
    core = supervisor(TWO_VISITS)
    events = core.step(observe(0.0)).events
    formulated = [e.detail["goal"] for e in events if e.detail.get("status") == "formulated"]
    assert formulated == [f"g{n}" for n in range(1, 7)]


def test_a_goal_whose_start_is_to_come_is_held_back_until_then() -> None:
    core = supervisor("be at a during 00:01:00-00:02:00\n")  # g1 wait at a, g2 hold a
    for _ in run(core, 10.0):
        pass
    assert goal(core, "g1").status == "dispatched"
    assert goal(core, "g2").status == "formulated"
    assert core.explain() == ["g2 (t1 be-at a): held back: waiting for 00:01:00"]
    for _ in run(core, 59.5, start=10.5):
        pass
    assert goal(core, "g2").status == "formulated"
    core.step(observe(60.0))
    assert goal(core, "g2").status == "dispatched"
    assert core.explain() == []


def test_goals_queued_behind_others_say_so() -> None:
    core = supervisor(TWO_VISITS)
    core.step(observe(0.0))
    explained = core.explain()
    assert explained[0] == "g2 (t1 be-at c): held back: waiting for 00:00:46"
    assert explained[1:] == [
        f"g{n} ({'t1 be-at c' if n == 3 else 't2 be-at a'}): held back: queued after g{n - 1}"
        for n in range(3, 7)
    ]


def test_one_positional_goal_at_a_time() -> None:
    core = supervisor(TWO_VISITS, factory=scripted(g1={"late": 30.0}))  # g1 30 s late
    busy_seen = False
    for t, _ in run(core, 330.0):
        active = [
            view.id
            for view in core.goals()
            if view.status in ("committed", "dispatched", "finished")
        ]
        assert len(active) <= 1, (t, active)
        if t == 60.0:
            assert goal(core, "g2").status == "expanded"  # its start has come
            assert "g2 (t1 be-at c): held back: robot busy with g1" in core.explain()
            busy_seen = True
    assert busy_seen
    assert core.finished


def test_a_failed_route_raises_its_cost_and_replans_the_other_way_round() -> None:
    core = supervisor(TWO_VISITS, factory=scripted(g1={"fail_at": 20.0, "leg": ("b", "c")}))
    events = [e for t, out in run(core, 300.0) for e in out.events]
    assert core.finished
    failed = goal(core, "g1")
    assert (failed.verdict, failed.reason) == ("failed", "no progress on b→c")
    costs = [
        (e.detail["from"], e.detail["to"], e.detail["cost"])
        for e in events
        if e.kind == "route-cost"
    ]
    assert costs == [("b", "c", 1000.0), ("c", "b", 1000.0)]  # and kept: there is another way
    replans = [e.detail for e in events if e.kind == "replan"]
    assert replans == [{"goal": "g1", "blocked": "b→c"}]
    retry = goal(core, "g1-2")  # from where the blocked leg starts, round by a and d
    assert (retry.places, retry.verdict) == (("b", "a", "d", "c"), "done")
    changes = [(e.detail["goal"], e.detail["status"]) for e in events if e.kind == "goal"]
    assert changes.index(("g2", "dispatched")) > changes.index(("g1-2", "evaluated"))
    assert goal(core, "g4").places == ("c", "d", "a")  # c, b, a unblocked


def test_a_blocked_route_with_no_other_way_holds_the_goal_back_then_is_tried_again() -> None:
    core = supervisor(
        "be at c during 00:01:30-00:02:00\n",
        network=LINE,
        factory=scripted(g1={"fail_at": 20.0, "leg": ("b", "c")}),
    )
    for _ in run(core, 30.0):
        pass
    assert goal(core, "g1-2").places == ("b", "c")
    assert "g1-2 (t1 be-at c): held back: route b→c blocked" in core.explain()
    for _ in run(core, 200.0, start=30.5):
        pass
    assert goal(core, "g1-2").verdict == "done"  # tried again 60 s after the block
    assert core.finished


def test_after_a_last_failed_attempt_the_goals_at_the_unreached_place_fail() -> None:
    """And the next route starts from the last place the robot reached."""
    fail = {"fail_at": 0.0, "leg": ("b", "c")}
    core = supervisor(
        TWO_VISITS,
        network=LINE,
        factory=scripted(g1={"fail_at": 20.0, "leg": ("b", "c")}, **{"g1-2": fail, "g1-3": fail}),
    )
    for _ in run(core, 400.0):
        pass
    assert core.finished
    assert [goal(core, g).verdict for g in ("g1", "g1-2", "g1-3")] == ["failed"] * 3
    for abandoned in ("g2", "g3"):  # the wait and the hold at c
        view = goal(core, abandoned)
        assert (view.verdict, view.reason) == ("failed", "never reached c: g1-3 failed")
    back = goal(core, "g4")
    assert (back.places, back.verdict) == (("b", "a"), "done")
    assert [goal(core, g).verdict for g in ("g5", "g6")] == ["done", "done"]
    assert core.explain()[:2] == [
        "g2 (t1 be-at c): not dispatched: never reached c: g1-3 failed",
        "g3 (t1 be-at c): not dispatched: never reached c: g1-3 failed",
    ]


def test_a_goal_that_ended_without_being_dispatched_is_explained() -> None:
    mission = parse_mission("be at c during 00:01:30-00:02:00\n")
    plan = plan_mission(mission, RING, build_graph(RING), "a")
    graph = build_graph(RING)
    graph.remove_edges_from([("b", "c"), ("d", "c")])  # c cannot be reached any more
    core = SupervisorCore(RING, graph, mission, plan, behaviour_factory=SCRIPTED)
    core.step(observe(0.0))
    assert goal(core, "g1").verdict == "failed"
    assert core.explain()[0] == "g1 (t1 be-at c): not dispatched: no route from a to c"


def test_a_watch_turns_one_percept_inside_its_region_and_window_into_one_alarm() -> None:
    core = supervisor("signal intruder within east during 00:01:00-00:02:00\n")
    alarms = []
    for t, out in run(core, 150.0):
        alarms += out.alarms
        if t == 30.0:
            core.percept("intruder", 10.5, 5.0, t)  # inside, before the window
        if t == 70.0:
            core.percept("intruder", 10.5, 5.0, t)  # inside, in the window
            core.percept("intruder", 3.0, 5.0, t)  # outside the region
            core.percept("box", 10.0, 5.0, t)  # not the event watched for
        if t == 130.0:
            core.percept("intruder", 10.0, 4.0, t)  # inside, after the window
    assert [(a.t, a.event, a.region, a.x, a.y) for a in alarms] == [
        (70.0, "intruder", "east", 10.5, 5.0)
    ]
    watch = goal(core, "g1")
    assert (watch.kind, watch.status, watch.reason) == ("watch", "evaluated", "window closed")


def test_a_users_rules_fire_alongside_the_shipped_ones(tmp_path: Path) -> None:
    (tmp_path / "praise.clp").write_text(
        """
(defrule EVALUATE::praise
   (goal (id ?id) (status evaluated) (verdict done))
   =>
   (assert (request (kind praise) (goal ?id) (args "well done"))))

(defrule arrived
   (goal (id ?id) (kind route) (status evaluated))
   =>
   (printout t "arrived after " ?id crlf))
"""
    )
    core = supervisor("be at c during 00:01:00-00:01:30\n", rule_dirs=(tmp_path,))
    events = [e for _, out in run(core, 100.0) for e in out.events]
    praise = [(e.task, e.detail) for e in events if e.kind == "praise"]
    assert praise[0] == ("t1", {"goal": "g1", "args": ["well done"]})
    assert [detail["goal"] for _, detail in praise] == [view.id for view in core.goals()]
    printed = [e.detail["text"] for e in events if e.kind == "rules"]
    assert printed == ["arrived after g1"]


def test_a_users_file_with_a_syntax_error_is_refused_with_its_name(tmp_path: Path) -> None:
    bad = tmp_path / "bad.clp"
    bad.write_text("(defrule oops\n   (goal (status\n   =>\n")
    with pytest.raises(InvalidInput) as error:
        supervisor(TWO_VISITS, rule_dirs=(tmp_path,))
    assert error.value.diagnostics[0].file == str(bad)


def test_the_default_factory_dispatches_the_real_behaviours() -> None:
    graph = build_graph(RING)
    behaviours = Behaviours(RING, graph)
    route = behaviours(DispatchRequest("g1", "t1", "route", ("a", "b", "c"), 0.0, 50.0))
    assert isinstance(route, RouteLegs)
    wait = behaviours(DispatchRequest("g2", "t1", "wait", ("c",), 50, 60))
    assert isinstance(wait, Hold) and wait.until == 60  # waiting at c, it holds c
    assert isinstance(behaviours(DispatchRequest("g3", "t1", "hold", ("c",), 60, 90)), Hold)
    visit = behaviours(DispatchRequest("g4", "t1", "visit", ("c",), 90, 100))
    assert isinstance(visit, Survey) and visit.status is Status.running  # c: turn
    assert behaviours(DispatchRequest("g5", "t2", "watch", ("b", "c"), 0, 300)) is None


def test_a_route_of_clothoid_legs_is_one_follow_route() -> None:
    network = PlaceNetwork(
        name="bend",
        places={"a": Place(x=0, y=0), "b": Place(x=4, y=0), "c": Place(x=8, y=2)},
        routes=[
            Route(from_="a", to="b", procedure="clothoid", speed=0.4),
            Route(from_="b", to="c", procedure="clothoid", speed=0.4),
        ],
    )
    route = Behaviours(network, build_graph(network))(
        DispatchRequest("g1", "t1", "route", ("a", "b", "c"), 0.0, 30.0)
    )
    assert isinstance(route, RouteLegs)
    assert [places for places, _ in route.stretches] == [["a", "b", "c"]]
    assert all(isinstance(behaviour, FollowRoute) for _, behaviour in route.stretches)


def test_a_robot_that_cannot_move_fails_its_route_on_the_first_leg() -> None:
    core = supervisor("be at c during 00:01:30-00:02:00\n", factory=None)
    commands = [command for _, out in run(core, 40.0) for command in out.commands]
    assert commands[0].startswith("m 10.000")
    failed = goal(core, "g1")
    assert failed.verdict == "failed"
    assert failed.reason.endswith("on a→b")
    assert goal(core, "g1-2").places == ("a", "d", "c")


def test_cancelling_a_task_ends_its_goals_and_stops_the_robot_the_others_go_on() -> None:
    core = supervisor(TWO_VISITS)
    for _ in run(core, 10.0):
        pass
    assert goal(core, "g1").status == "dispatched"  # on its way to c
    with pytest.raises(ValueError, match="no task 't9' in the mission"):
        core.cancel("t9")
    assert core.cancel("t1") == ["t1"]
    out = core.step(observe(10.5))
    assert out.commands[0] == "stop"
    for cancelled in ("g1", "g2", "g3"):
        assert (goal(core, cancelled).verdict, goal(core, cancelled).reason) == (
            "failed",
            "cancelled",
        )
    for _ in run(core, 300.0, start=11.0):
        pass
    assert [goal(core, g).verdict for g in ("g4", "g5", "g6")] == ["done"] * 3
    assert core.finished


def test_cancelling_the_mission_ends_every_goal() -> None:
    core = supervisor(TWO_VISITS)
    core.step(observe(0.0))
    assert core.cancel() == ["t1", "t2"]
    core.step(observe(0.5))
    assert core.finished
    assert {view.reason for view in core.goals()} == {"cancelled"}


def test_after_a_cancel_on_a_route_the_next_route_starts_from_the_last_place_reached() -> None:
    core = supervisor(TWO_VISITS, factory=None)  # the real behaviours; the robot stays at a
    for _ in run(core, 10.0):
        pass
    assert goal(core, "g1").status == "dispatched"  # a, b, c: on the leg a→b
    core.cancel("t1")
    for _ in run(core, 20.0, start=10.5):
        pass
    assert goal(core, "g4").places == ("a",)  # not c, b, a: it never got to c


def test_cancelling_a_signal_task_ends_its_watch_and_no_alarm_follows() -> None:
    core = supervisor("signal intruder within east during 00:00:00-00:05:00\n")
    core.step(observe(0.0))
    (watch,) = core.goals()
    assert (watch.kind, watch.status) == ("watch", "dispatched")
    assert core.cancel("t1") == ["t1"]
    core.step(observe(0.5))
    assert (goal(core, watch.id).verdict, goal(core, watch.id).reason) == ("failed", "cancelled")
    assert core.finished
    core.percept("intruder", 10.0, 5.0, 1.0)  # inside east, inside the window
    assert core.step(observe(1.0)).alarms == []
    assert core.cancel("t1") == []  # over already: nothing more to cancel


def test_a_robot_lost_fails_every_goal_not_over_and_stops_the_running_one() -> None:
    core = supervisor(
        TWO_VISITS + "signal intruder within east during 00:00:00-00:05:00\n", factory=None
    )  # the real behaviours
    for _ in run(core, 10.0):
        pass
    assert goal(core, "g1").status == "dispatched"  # on the route a→b→c
    core.percept("lost", 0.0, 0.0, 10.0, {"why": "ambiguous"})
    out = core.step(observe(10.1))
    assert "stop" in out.commands
    for _ in run(core, 12.0, start=10.2):
        pass
    lost = "robot lost: kidnap not recovered"
    assert core.finished
    assert {(g.verdict, g.reason) for g in core.goals()} == {("failed", lost)}
    assert core.wakes_at() is not None  # nothing runs that needs the robot watched


WATCHED_VISIT = """\
be at a during 00:01:00-00:02:00
signal intruder within east during 00:00:00-00:03:00
"""


def test_a_resting_supervisor_says_when_it_next_needs_a_step() -> None:
    core = supervisor(WATCHED_VISIT, factory=None)  # the real behaviours: wait, hold, watch
    wakes = {t: core.wakes_at() for t, _ in run(core, 190.0)}
    assert wakes[10.0] == 12.0  # waiting: MAX_SLEEP, for the rules' own timers
    assert wakes[59.0] == 60.0  # the wait ends, the hold starts
    assert wakes[61.0] is None  # holding: each cycle it looks where the robot is
    assert wakes[121.0] == 123.0 and wakes[179.0] == 180.0  # watching only: the window's end
    assert core.finished


def test_stepping_only_when_it_asks_changes_nothing() -> None:
    """A supervisor stepped on the cycles it asks for (and any percept) tells the same
    events, at the same times, as one stepped every cycle."""
    every, asked = supervisor(WATCHED_VISIT, factory=None), supervisor(WATCHED_VISIT, factory=None)
    told: dict[str, list[tuple[float, str, object]]] = {"every": [], "asked": []}
    wake, steps = 0.0, 0
    for k in range(round(200.0 / DT) + 1):
        t = k * DT
        if k == 301:  # an intruder in the east region, seen at 150.5 s (watching only)
            every.percept("intruder", 10.0, 5.0, t)
            asked.percept("intruder", 10.0, 5.0, t)
            wake = t
        for name, core in (("every", every), ("asked", asked)):
            if name == "asked" and t < wake - 1e-9:
                continue
            out = core.step(observe(t))
            told[name] += [(e.t, e.kind, e.detail) for e in out.events]
            told[name] += [(a.t, "alarm", a.region) for a in out.alarms]
            if name == "asked":
                steps += 1
                wake = core.wakes_at() or t + DT
    assert told["asked"] == told["every"]
    assert any(kind == "alarm" for _, kind, _ in told["every"])
    assert steps < 200  # of 401
