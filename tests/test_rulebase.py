"""The rule base: the shipped contexts, the facts Python asserts, the graph queries the
rules call, and a user's own rule files."""

from __future__ import annotations

from pathlib import Path

import pytest

from ronde.diagnostics import InvalidInput
from ronde.missions.planner import plan_mission
from ronde.missions.taskfile import parse_mission
from ronde.places.graph import build_graph
from ronde.places.model import Place, PlaceNetwork, Route
from ronde.places.regions import distance_to_segment, in_area
from ronde.supervisor.rulebase import RuleBase

CONTEXTS = ["MAIN", "REPORT", "EVALUATE", "SELECT", "EXPAND", "COMMIT", "DISPATCH"]

# After the example building of docs/files.md §2, less its walls.
LAB = PlaceNetwork(
    name="lifia-lab",
    frame="lab",
    places={
        "hall": Place(x=0.0, y=0.0),
        "door-a": Place(x=6.0, y=0.0, heading=90, radius=0.3),
        "office-1": Place(x=6.0, y=4.0),
    },
    routes=[
        Route(from_="hall", to="door-a", speed=0.5, surveillance=["watch"]),
        Route(from_="door-a", to="office-1", procedure="follow-wall", speed=0.3),
    ],
    regions={"east-wing": ["door-a", "office-1"]},
)
MISSION = """\
be at door-a during 00:01:00-00:02:00
signal intruder within east-wing during 00:00:00-00:10:00
"""


def lab_rules(rule_dirs: tuple[Path, ...] = ()) -> RuleBase:
    rules = RuleBase(rule_dirs)
    rules.assert_network(LAB, build_graph(LAB))
    return rules


def facts(rules: RuleBase, template: str) -> list[dict]:
    return [dict(fact) for fact in rules.env.find_template(template).facts()]


def test_the_shipped_rule_base_loads_its_contexts() -> None:
    rules = RuleBase()
    assert [module.name for module in rules.env.modules()] == CONTEXTS
    status = dict((slot.name, slot) for slot in rules.env.find_template("goal").slots)["status"]
    assert status.allowed_values == (
        "formulated",
        "selected",
        "expanded",
        "committed",
        "dispatched",
        "finished",
        "evaluated",
    )


def test_the_network_of_places_becomes_facts() -> None:
    rules = lab_rules()
    assert {f["name"]: (f["x"], f["y"], f["radius"]) for f in facts(rules, "place")} == {
        "hall": (0.0, 0.0, 0.5),
        "door-a": (6.0, 0.0, 0.3),
        "office-1": (6.0, 4.0, 0.5),
    }
    routes = {(f["from"], f["to"]): f for f in facts(rules, "route")}
    assert set(routes) == {
        ("hall", "door-a"),
        ("door-a", "hall"),
        ("door-a", "office-1"),
        ("office-1", "door-a"),
    }
    corridor = routes[("hall", "door-a")]
    assert (corridor["length"], corridor["time"], corridor["cost"]) == (6.0, 12.0, 1.0)
    assert routes[("office-1", "door-a")]["procedure"] == "follow-wall"
    assert facts(rules, "region") == [{"name": "east-wing", "places": ("door-a", "office-1")}]


def test_the_tasks_and_the_plans_subgoals_become_facts() -> None:
    rules = lab_rules()
    mission = parse_mission(MISSION)
    rules.assert_mission(mission)
    ids = rules.assert_plan(plan_mission(mission, LAB, build_graph(LAB), "hall"))
    tasks = {f["id"]: f for f in facts(rules, "task")}
    assert (tasks["t1"]["kind"], tasks["t1"]["place"], tasks["t1"]["start"]) == (
        "be-at",
        "door-a",
        60.0,
    )
    assert (tasks["t2"]["event"], tasks["t2"]["region"]) == ("intruder", "east-wing")
    goals = {f["id"]: f for f in facts(rules, "goal")}
    assert [(goals[g]["kind"], goals[g]["after"]) for g in ids] == [
        ("route", "none"),
        ("watch", "none"),  # watches run alongside
        ("wait", "g1"),
        ("hold", "g3"),
    ]
    assert all(goals[g]["status"] == "formulated" for g in ids)
    assert goals["g1"]["places"] == ("hall", "door-a")
    assert goals["g2"]["region"] == "east-wing"


def test_the_rules_ask_python_for_routes_and_regions() -> None:
    rules = lab_rules()
    assert rules.env.eval("(ronde-route hall office-1)") == ("hall", "door-a", "office-1")
    assert rules.env.eval("(ronde-route hall cellar)") == ()
    assert rules.env.eval("(ronde-in-region east-wing 6.5 2.0)") == "TRUE"
    assert rules.env.eval("(ronde-in-region east-wing 0.0 0.0)") == "FALSE"
    assert rules.env.eval("(ronde-in-region west-wing 6.0 2.0)") == "FALSE"
    assert rules.env.eval("(ronde-time 3725.4)") == "01:02:05"


def test_a_users_rules_are_loaded_after_the_shipped_ones_and_fire(tmp_path: Path) -> None:
    (tmp_path / "b-late.clp").write_text(
        """
(deftemplate late (slot t))

(defrule late
   (clock (t ?t&:(> ?t 5.0)))
   (not (late))
   =>
   (assert (late (t ?t)))
   (printout t "late at " ?t crlf))
"""
    )
    (tmp_path / "a-watch.clp").write_text(
        """
(defrule EVALUATE::seen
   (percept (id ?p) (kind box))
   =>
   (assert (request (kind seen) (args ?p))))
"""
    )
    rules = lab_rules((tmp_path,))
    rules.set_clock(6.0)
    rules.assert_percept("box", 1.0, 2.0, 6.0)
    rules.cycle()
    assert facts(rules, "late") == [{"t": 6.0}]
    assert rules.take_output() == ["late at 6.0"]
    assert [(r.kind, r.args) for r in rules.take_requests()] == [("seen", ("p1",))]
    assert rules.take_requests() == []


def test_a_users_file_with_a_syntax_error_is_refused_naming_it_and_the_line(
    tmp_path: Path,
) -> None:
    (tmp_path / "good.clp").write_text("(defrule fine (clock) =>)\n")
    bad = tmp_path / "bad.clp"
    bad.write_text("(defrule misspelt\n   (goal (stauts done))\n   =>)\n\n(defrule (clock) =>)\n")
    with pytest.raises(InvalidInput) as error:
        lab_rules((tmp_path,))
    found = [(d.file, d.line) for d in error.value.diagnostics]
    assert found == [(str(bad), 2), (str(bad), 5)]
    assert "Invalid slot 'stauts'" in error.value.diagnostics[0].message
    assert "Missing name for defrule" in error.value.diagnostics[1].message


def test_a_rule_dir_that_is_missing_or_empty_is_refused(tmp_path: Path) -> None:
    with pytest.raises(InvalidInput, match="no such directory"):
        RuleBase((tmp_path / "nowhere",))
    with pytest.raises(InvalidInput, match=r"no \.clp rule files"):
        RuleBase((tmp_path,))


def test_a_rule_that_fails_while_running_is_reported_not_raised_as_a_traceback(
    tmp_path: Path,
) -> None:
    (tmp_path / "boom.clp").write_text(
        "(defrule boom (clock (t ?t&:(> ?t 1))) => (printout t (/ ?t 0) crlf))\n"
    )
    rules = lab_rules((tmp_path,))
    rules.set_clock(2.0)
    with pytest.raises(InvalidInput, match=r"divide by zero.*defrule 'boom'"):
        rules.cycle()


def test_a_regions_area_is_the_hull_of_its_places_widened_by_a_margin() -> None:
    square = [(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0), (2.0, 2.0)]
    assert in_area(square, (2.0, 3.0), 0.0)
    assert in_area(square, (5.0, 2.0), 1.5)
    assert not in_area(square, (5.0, 2.0), 0.5)
    assert in_area([(0.0, 0.0), (4.0, 0.0)], (2.0, 1.0), 1.5)  # a line of places
    assert not in_area([(0.0, 0.0), (4.0, 0.0)], (5.0, 1.5), 1.5)
    assert in_area([(1.0, 1.0)], (1.0, 2.0), 1.5)  # a single place
    assert distance_to_segment((3.0, 4.0), (0.0, 0.0), (0.0, 0.0)) == 5.0
