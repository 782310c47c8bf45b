"""Runs flown without a terminal, for `ronde scenario` and for tests (docs/files.md §5,
docs/runs.md): a scenario's run for each seed, a run flown quietly into its report, and what
each task came to against what its scenario expected (and, for a robot whose localization
it bounds, whether the estimate stayed within the bound)."""

from __future__ import annotations

import base64
import dataclasses
import functools
import math
import pickle
import signal
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import msgspec

from ronde.launch import in_child
from ronde.missions.planner import Infeasible
from ronde.missions.times import format_time
from ronde.run import Interrupted, RobotRun, RunSpec, plan_robots, run
from ronde.scenario import Bound, Scenario
from ronde.scoring import Verdict

INFEASIBLE = "infeasible"  # what a task comes to when the planner refuses its mission
FEASIBLE = "feasible"  # what missions expected infeasible come to when it does not
LOCALIZATION = "localization"  # the outcome of a robot's localization bound, beside its tasks'
WITHIN, BEYOND = "within", "beyond"  # what it comes to
CONTACTS = "contacts"  # the task of the outcome that counts a robot's contacts


@dataclass(frozen=True)
class Flight:
    """A run flown: each robot's verdicts, the report as report.json holds it, and the
    folder with the run's files (report.json, run.png, run.mcap, logs/)."""

    verdicts: dict[str, list[Verdict]]
    report: dict[str, Any]
    out: Path

    @property
    def success(self) -> bool:
        """Whether every task of every robot succeeded."""
        return bool(self.report["success"])

    def verdict(self, task: str, robot: str | None = None) -> Verdict:
        """The verdict of `task` (t1, t2, ...) of `robot`, by default the run's only one."""
        if robot is None:
            if len(self.verdicts) != 1:
                raise ValueError(f"name the robot: this run has {', '.join(self.verdicts)}")
            (robot,) = self.verdicts
        found = {verdict.task: verdict for verdict in self.verdicts[robot]}
        if task not in found:
            raise KeyError(f"{robot} has no task {task!r}: its tasks are {', '.join(found)}")
        return found[task]

    def __repr__(self) -> str:
        told = "; ".join(
            f"{robot} {v.task} {'success' if v.success else 'failure'}: {v.detail}"
            for robot, verdicts in self.verdicts.items()
            for v in verdicts
        )
        return f"Flight({told}; stopped: {self.report['stopped_by']}; files in {self.out})"


def fly(spec: RunSpec) -> Flight:
    """Fly `spec` printing nothing, and write its report.json and run.png. A SIGINT stops
    the run's nodes, then raises KeyboardInterrupt, as the one who pressed Ctrl-C expects.
    The run is flown by a child process (its nodes are forked from it, which only a
    process without a zenoh session or threads of its own may do); what it raises, this
    raises."""
    code, flown = in_child(functools.partial(_flown, spec))
    if flown is None:
        raise RuntimeError(f"the run into {spec.out} failed (exit code {code}): see above")
    if "raised" in flown:
        raised = pickle.loads(base64.b64decode(flown["raised"]))
        if isinstance(raised, Interrupted) and raised.signum == signal.SIGINT:
            raise KeyboardInterrupt(str(raised)) from None
        raise raised
    verdicts = {
        robot: [Verdict(**verdict) for verdict in judged]
        for robot, judged in flown["verdicts"].items()
    }
    return Flight(verdicts, flown["report"], spec.out)


def _flown(spec: RunSpec) -> dict[str, Any]:
    """`fly` in its child: the verdicts and the report, or what the run raised, pickled."""
    from ronde.drawer import Drawer
    from ronde.report import save_report

    try:
        with Drawer(spec) as drawer:  # run.png, drawn beside the run
            flown = run(
                spec,
                on_progress=lambda t, end: drawer.progress(t),
                on_planned=drawer.start,
                on_ended=drawer.ended,
            )
            judged, report = save_report(flown, drawer)
    except Exception as exc:
        try:
            raised = pickle.dumps(exc)
            pickle.loads(raised)  # some exceptions pickle but cannot be rebuilt
        except Exception:
            raised = pickle.dumps(RuntimeError(f"{type(exc).__name__}: {exc}"))
        return {"raised": base64.b64encode(raised).decode()}
    verdicts = {robot: [dataclasses.asdict(v) for v in found] for robot, found in judged.items()}
    return {"verdicts": verdicts, "report": report}


def scenario_runs(scenario: Scenario, out: Path) -> dict[int, RunSpec]:
    """The run of `scenario` for each of its seeds, each into out/seed-N; the robots'
    missions and the world script are written into `out`, for the nodes to read."""
    out.mkdir(parents=True, exist_ok=True)
    missions = {}
    for robot in scenario.robots:
        mission_file = out / f"{robot.name}.mission"
        mission_file.write_text(robot.mission_text)
        missions[robot.name] = mission_file.resolve()
    world = None
    if scenario.world.events:
        world = (out / "world.yaml").resolve()
        world.write_bytes(msgspec.json.encode(list(scenario.world.events)))
    runs = {}
    for seed in scenario.seeds:
        robots = []
        for i, robot in enumerate(scenario.robots):  # robot i flies sim seed `seed + i`
            calibration = calibration_file(out, seed + i) if robot.calibrated else None
            robots.append(
                RobotRun(robot.name, robot.start, robot.mission, missions[robot.name], calibration)
            )
        runs[seed] = RunSpec(
            places=scenario.places,
            network=scenario.network,
            robots=tuple(robots),
            out=out / f"seed-{seed}",
            seed=seed,
            world=world,
            timeout=scenario.timeout,
        )
    return runs


def calibration_file(out: Path, seed: int) -> Path:
    """The calibration file of the robot the sim builds for sim seed `seed`, measured as
    `ronde calibrate` measures it, written into `out` once."""
    from ronde.calibrate import calibrate
    from ronde.calibration import dump_calibration
    from ronde.robot import RobotConfig

    path = (out / f"seed-{seed}.calibration.yaml").resolve()
    if not path.is_file():
        measured = calibrate(RobotConfig(), seed).calibration()
        path.write_text(dump_calibration(measured))
    return path


@dataclass(frozen=True)
class Outcome:
    """What a task of a scenario came to on one seed, against what was expected. A scenario
    expected infeasible has one outcome a seed, of no robot and no task."""

    seed: int
    robot: str | None
    task: str | None
    expected: str  # success, failure or infeasible
    got: str  # success, failure, infeasible or feasible
    detail: str

    @property
    def as_expected(self) -> bool:
        return self.got == self.expected

    def __str__(self) -> str:
        what = f"{self.robot} {self.task}" if self.task is not None else "the missions"
        return f"seed {self.seed}: {what} expected {self.expected}, got {self.got} ({self.detail})"


def planned(scenario: Scenario, spec: RunSpec) -> list[Outcome] | None:
    """The outcomes the planner decides before anything flies: every task's when it refuses
    a mission, and the one of a scenario expected infeasible; None when the run must fly."""
    try:
        plan_robots(spec)
    except Infeasible as exc:
        detail = "; ".join(exc.reasons)
        if scenario.expect_infeasible:
            return [Outcome(spec.seed, None, None, INFEASIBLE, INFEASIBLE, detail)]
        return [
            Outcome(spec.seed, robot.name, task, expected, INFEASIBLE, detail)
            for robot in scenario.robots
            for task, expected in robot.expect.items()
        ]
    if scenario.expect_infeasible:
        accepted = "the planner accepted every mission"
        return [Outcome(spec.seed, None, None, INFEASIBLE, FEASIBLE, accepted)]
    return None


def judged(
    scenario: Scenario,
    seed: int,
    verdicts: dict[str, list[Verdict]],
    report: dict[str, Any] | None = None,
) -> list[Outcome]:
    """Every task's outcome in a run that flew (its `report` as report.json holds it), the
    localization's of every robot the scenario bounds, and the contacts of each robot whose
    scenario expects a number of them (task CONTACTS)."""
    outcomes = [
        Outcome(
            seed,
            robot.name,
            verdict.task,
            robot.expect[verdict.task],
            "success" if verdict.success else "failure",
            verdict.detail,
        )
        for robot in scenario.robots
        for verdict in verdicts[robot.name]
    ]
    for robot in scenario.robots:
        if robot.localization is not None and report is not None:
            found = report["robots"][robot.name]["localization"]
            outcomes.append(localized(seed, robot.name, robot.localization, found))
        if robot.contacts is None or report is None:
            continue
        found = report["robots"][robot.name]["contacts"]
        touched = "; ".join(
            f"{format_time(c['t'])} {c['with']} at ({c['x']:.2f}, {c['y']:.2f})"
            for c in found["list"]
        )
        outcomes.append(
            Outcome(
                seed,
                robot.name,
                CONTACTS,
                f"{robot.contacts} contacts",
                f"{found['count']} contacts",
                touched or "the robot touched nothing",
            )
        )
    return outcomes


def localized(seed: int, robot: str, bound: Bound, found: dict[str, float]) -> Outcome:
    """Whether the robot's estimate stayed within the bound (report.json's localization)."""
    rms, largest = found.get("rms_m", math.inf), found.get("max_m", math.inf)
    within = rms <= bound.rms and largest <= bound.max
    detail = (
        f"position error rms {rms:.3f} m (at most {bound.rms:g}), "
        f"max {largest:.3f} m (at most {bound.max:g}), "
        f"over {found.get('samples', 0)} estimates"
    )
    return Outcome(seed, robot, LOCALIZATION, WITHIN, WITHIN if within else BEYOND, detail)
