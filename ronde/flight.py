"""Runs flown without a terminal, for `ronde scenario` and for tests (DESIGN §4-5): a
scenario's run for each seed, a run flown quietly into its report, and what each task came
to against what its scenario expected."""

from __future__ import annotations

import signal
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import msgspec

from ronde.missions.planner import Infeasible
from ronde.run import Interrupted, RobotRun, RunSpec, plan_robots, run
from ronde.scenario import Scenario
from ronde.scoring import Verdict

INFEASIBLE = "infeasible"  # what a task comes to when the planner refuses its mission
FEASIBLE = "feasible"  # what missions expected infeasible come to when it does not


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
    the run's nodes, then raises KeyboardInterrupt, as the one who pressed Ctrl-C expects."""
    from ronde.report import save_report  # matplotlib's import: only once a run has flown

    try:
        result = run(spec)
    except Interrupted as exc:
        if exc.signum == signal.SIGINT:
            raise KeyboardInterrupt(str(exc)) from None
        raise
    judged, report = save_report(result)
    return Flight(judged, report, spec.out)


def scenario_runs(scenario: Scenario, out: Path) -> dict[int, RunSpec]:
    """The run of `scenario` for each of its seeds, each into out/seed-N; the robots'
    missions and the world script are written into `out`, for the nodes to read."""
    out.mkdir(parents=True, exist_ok=True)
    robots = []
    for robot in scenario.robots:
        mission_file = out / f"{robot.name}.mission"
        mission_file.write_text(robot.mission_text)
        robots.append(RobotRun(robot.name, robot.start, robot.mission, mission_file.resolve()))
    world = None
    if scenario.world.events:
        world = (out / "world.yaml").resolve()
        world.write_bytes(msgspec.json.encode(list(scenario.world.events)))
    return {
        seed: RunSpec(
            places=scenario.places,
            network=scenario.network,
            robots=tuple(robots),
            out=out / f"seed-{seed}",
            seed=seed,
            world=world,
            timeout=scenario.timeout,
        )
        for seed in scenario.seeds
    }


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


def judged(scenario: Scenario, seed: int, verdicts: dict[str, list[Verdict]]) -> list[Outcome]:
    """Every task's outcome in a run that flew."""
    return [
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
