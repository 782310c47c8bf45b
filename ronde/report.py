"""What a run leaves behind (docs/runs.md): `report.json`, `run.png`, and the verdicts printed."""

from __future__ import annotations

import json
import math
from dataclasses import asdict
from itertools import pairwise
from typing import TYPE_CHECKING, Any

import msgspec
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from ronde.angles import wrap
from ronde.run import RobotLog, RunResult
from ronde.scoring import Verdict, judge
from ronde.wire import MissionPlan

if TYPE_CHECKING:
    from ronde.drawer import Drawer


def localization(log: RobotLog) -> dict[str, float]:
    """Error of the vehicle's estimate against truth at the same sim times, from the first
    tick on (before it the vehicle has not yet been told where it was put)."""
    truth = {round(s.t, 6): s for s in log.truths}
    pairs = [(p, truth[round(p.t, 6)]) for p in log.poses if p.t > 0 and round(p.t, 6) in truth]
    if not pairs:
        return {"samples": 0}
    errors = [math.hypot(p.x - s.x, p.y - s.y) for p, s in pairs]
    heading = [abs(math.degrees(wrap(p.theta - s.theta))) for p, s in pairs]
    return {
        "samples": len(pairs),
        "mean_m": sum(errors) / len(errors),
        "rms_m": math.sqrt(sum(e * e for e in errors) / len(errors)),
        "max_m": max(errors),
        "final_m": errors[-1],
        "heading_rms_deg": math.sqrt(sum(h * h for h in heading) / len(heading)),
        "heading_max_deg": max(heading),
    }


def travelled(log: RobotLog) -> float:
    """The length of the robot's true path."""
    return sum(math.hypot(b.x - a.x, b.y - a.y) for a, b in pairwise(log.truths))


def contacts(log: RobotLog) -> dict[str, Any]:
    """Every time the robot's body began touching something (the sim's "collision"
    events): how many, and each one's time, what it touched and where."""
    touched = [
        {"t": e.t, "with": e.detail.get("with"), "x": e.detail.get("x"), "y": e.detail.get("y")}
        for e in log.sim_events
        if e.kind == "collision"
    ]
    return {"count": len(touched), "list": touched}


def restarts(log: RobotLog) -> list[dict[str, Any]]:
    """Every restart of a node the sim announced (a "restart" event): its sim time, the
    node, why (killed or stalled) and when its replacement joins."""
    return [
        {
            "t": e.t,
            "node": e.detail.get("node"),
            "cause": e.detail.get("cause"),
            "joins": e.detail.get("joins"),
        }
        for e in log.sim_events
        if e.kind == "restart"
    ]


def verdicts(result: RunResult) -> dict[str, list[Verdict]]:
    network = result.spec.network
    judged = {}
    for robot in result.spec.robots:
        log = result.logs[robot.name]
        cancelled = {e.task: e.t for e in log.events if e.kind == "cancelled" and e.task}
        judged[robot.name] = judge(
            network, robot.mission, log.truths, log.sim_events, log.alarms, cancelled=cancelled
        )
    return judged


def _planned(plan: MissionPlan | None) -> dict[str, Any] | None:
    """The plan the robot's supervisor announced (None if it announced none)."""
    if plan is None:
        return None
    return {
        "distance_m": plan.distance,
        "duration_s": plan.duration,
        "subgoals": [msgspec.to_builtins(subgoal) for subgoal in plan.subgoals],
    }


def summary(result: RunResult, judged: dict[str, list[Verdict]]) -> dict[str, Any]:
    sim = min((log.t for log in result.logs.values()), default=0.0)
    robots = {}
    for robot in result.spec.robots:
        log = result.logs[robot.name]
        robots[robot.name] = {
            "start": robot.start,
            "mission": str(robot.mission_file),
            "success": all(v.success for v in judged[robot.name]),
            "tasks": [asdict(v) for v in judged[robot.name]],
            "distance_m": travelled(log),
            "planned": _planned(log.plan),
            "localization": localization(log),
            "contacts": contacts(log),
            "restarts": restarts(log),
            "alarms": [{"t": a.t, "event": a.event, "region": a.region} for a in log.alarms],
            "percepts": len(log.percepts),
            "events": len(log.events),
            "explain": result.explain.get(robot.name, []),
        }
    return {
        "building": result.spec.network.name,
        "places": str(result.spec.places),
        "seed": result.spec.seed,
        "stopped_by": result.stopped_by,
        "sim_s": sim,
        "wall_s": result.wall,
        "real_time_factor": sim / result.wall if result.wall else None,
        "exits": result.exits,
        "nodes": result.usage,
        "clock": result.clock,
        "success": all(r["success"] for r in robots.values()),
        "robots": robots,
    }


def save_report(
    result: RunResult, drawer: Drawer | None = None
) -> tuple[dict[str, list[Verdict]], dict[str, Any]]:
    """Write report.json and run.png into the run's folder (run.png drawn by the run's
    `drawer` if given, here if not or if it drew none); the verdicts and the report."""
    judged, report = _save_json(result)
    _save_picture(result, judged, drawer)
    return judged, report


def _save_json(result: RunResult) -> tuple[dict[str, list[Verdict]], dict[str, Any]]:
    """Write report.json into the run's folder; the verdicts and the report."""
    judged = verdicts(result)
    report = summary(result, judged)
    (result.spec.out / "report.json").write_text(json.dumps(report, indent=2) + "\n")
    return judged, report


def _save_picture(
    result: RunResult, judged: dict[str, list[Verdict]], drawer: Drawer | None
) -> None:
    """run.png in the run's folder: drawn by the run's `drawer` if given, here if not or if
    it drew none."""
    if drawer is None or not drawer.wait():
        from ronde.picture import RunPicture  # matplotlib: only where the picture is drawn

        RunPicture(result.spec).save(result, judged, result.spec.out / "run.png")


def write_report(
    result: RunResult, console: Console, drawer: Drawer | None = None
) -> dict[str, list[Verdict]]:
    """Write report.json and run.png into the run's folder, print and return the verdicts
    (printed while the drawer finishes run.png)."""
    judged, report = _save_json(result)
    out = result.spec.out
    table = Table(title=f"{escape(report['building'])}: {report['stopped_by']}")
    for column in ("robot", "task", "verdict", "detail"):
        table.add_column(column)
    for name, robot_verdicts in judged.items():
        for v in robot_verdicts:
            mark = "[green]success[/green]" if v.success else "[red]failure[/red]"
            table.add_row(
                name, escape(f"{v.task} {v.text.split('#')[0].strip()}"), mark, escape(v.detail)
            )
    console.print(table)
    for name, robot in report["robots"].items():
        where = robot["localization"]
        console.print(
            f"{name}: {robot['distance_m']:.1f} m driven; localization error "
            f"rms {where.get('rms_m', math.nan):.3f} m, max {where.get('max_m', math.nan):.3f} m; "
            f"{robot['contacts']['count']} contact(s)"
        )
        for restart in robot["restarts"]:
            console.print(
                escape(
                    f"{name}: {restart['node']} restarted at {restart['t']:.1f} s "
                    f"({restart['cause']}), joined at {restart['joins']:.1f} s"
                )
            )
        for line in robot["explain"]:
            console.print(escape(f"{name}: {line}"))
    _save_picture(result, judged, drawer)
    if report["wall_s"] is None:
        console.print(
            f"{report['sim_s']:.0f} sim s, judged from the recording; wrote report.json and "
            f"run.png in {escape(str(out))}"
        )
    else:
        console.print(
            f"{report['sim_s']:.0f} sim s in {report['wall_s']:.1f} wall s "
            f"({report['real_time_factor']:.0f}x); wrote report.json, run.png and run.mcap "
            f"in {escape(str(out))}"
        )
    return judged
