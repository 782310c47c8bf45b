"""Commands that fly missions: `supervisor` (the node) and `run` (the whole robot)."""

from __future__ import annotations

import dataclasses
import functools
import json
import signal
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import msgspec
import typer
from rich.console import Console
from rich.markup import escape

from ronde.bus import HUB_ENDPOINT, BusOptions
from ronde.cli import CommandError, app, errors, options, starting
from ronde.cli.options import Level

if TYPE_CHECKING:
    from ronde.run import Interrupted, RunSpec
    from ronde.scenario import Scenario
    from ronde.scoring import Verdict

out = Console(highlight=False)
INFEASIBLE = 2
FAILED = 1


@app.command()
@options.node_options
def supervisor(
    node: options.NodeOptions,
    mission: Annotated[Path, typer.Option("--mission", help="Task file.")],
    places: options.Places = None,
    start: options.Start = None,
    rules: options.Rules = None,
    journal: Annotated[
        Path | None,
        typer.Option(
            "--journal",
            help="SQLite file journaling the mission's goals; one that holds this mission "
            "already is resumed from (docs/runs.md).",
        ),
    ] = None,
) -> None:
    """Run the supervisor: plan the mission, then fly it with the rule base (a node)."""
    import math

    from ronde.missions.planner import Infeasible, plan_mission
    from ronde.missions.taskfile import load_mission
    from ronde.places.graph import build_graph
    from ronde.supervisor.core import SupervisorCore
    from ronde.supervisor.node import serve

    building = options.network(places)
    start = options.start_place(building, start)
    tasks = load_mission(mission, building)
    graph = build_graph(building)
    try:
        plan = plan_mission(tasks, building, graph, start)
    except Infeasible as exc:
        raise CommandError("; ".join(exc.reasons)) from None
    core = SupervisorCore(building, graph, tasks, plan, rule_dirs=tuple(rules or ()))
    place = building.places[start]
    pose = (place.x, place.y, math.radians(place.heading or 0.0))
    serve(core, pose, node.robot, node.bus(), journal=journal)


@app.command()
@options.node_options
def mission(
    node: options.NodeOptions,
    request: Annotated[
        list[str] | None,
        typer.Argument(help="status (the default), cancel (the whole mission) or cancel TASK."),
    ] = None,
    timeout: options.Timeout = 2.0,
) -> None:
    """Ask a running supervisor for its mission's status, or cancel a task or the mission;
    print its JSON reply."""
    text = " ".join(request or ["status"])
    _ask(node.keys().mission, text, timeout, node.bus(), "supervisor")


def _ask(key: str, text: str, timeout: float, bus: BusOptions, who: str) -> None:
    """Query `key` with `text` until an answer comes or `timeout`; print the JSON reply on
    one line (machine-readable: no console wrapping); exit 2 unless it is ok."""
    import time

    import zenoh

    from ronde.bus import linked, open_session, unlinked

    deadline = time.monotonic() + timeout
    answers: list[zenoh.Sample] = []
    with open_session(bus) as session:
        while not answers and time.monotonic() < deadline:  # a new session finds routes late
            remaining = max(deadline - time.monotonic(), 0.01)
            replies = session.get(key, payload=text.encode(), timeout=remaining)
            answers = [r.ok for r in replies if r.ok is not None]
            if not answers:
                time.sleep(0.05)
        alone = not answers and not linked(session)
    if not answers:
        from ronde.secure import unanswered

        why = f"; linked to nothing: {unlinked(bus)}" if alone else unanswered(key, bus.config_file)
        raise CommandError(f"no {who} answered on {key} within {timeout:g} s{why}")
    reply = msgspec.json.decode(answers[0].payload.to_bytes())
    print(json.dumps(reply))
    if not reply.get("ok"):
        raise typer.Exit(2)


@app.command()
def run(
    mission: Annotated[
        Path | None, typer.Argument(help="Task file (default: the demo night round).")
    ] = None,
    places: options.Places = None,
    start: options.MissionStart = None,
    out_dir: Annotated[Path, typer.Option("--out", help="Where the run's files go.")] = Path(
        "out/run"
    ),
    seed: options.Seed = 0,
    realtime: options.Realtime = None,
    world: options.World = None,
    rules: options.Rules = None,
    explain: options.Explain = False,
    calibration: options.CalibrationFile = None,
    robot: options.Robot = "r1",
    listen: options.RunListen = HUB_ENDPOINT,
    foxglove: options.Foxglove = None,
    verbose: options.Verbose = False,
    quiet: options.Quiet = False,
    secure: Annotated[
        bool,
        typer.Option(
            "--secure",
            help="Access control: per-role passwords and rules; the operator's and the "
            "viewer's zenoh configs in OUT/secure/.",
        ),
    ] = False,
    tls_ca: options.TlsFile = None,
    tls_cert: options.TlsFile = None,
    tls_key: options.TlsFile = None,
) -> None:
    """Fly a mission: the sim (hosting the vehicle controller), perception and supervisor
    as processes on zenoh; exit 0 if and only if every task succeeded."""
    with starting():  # what the run is made of, read and checked
        from ronde.demo import DEMO_BUILDING, DEMO_MISSION, DEMO_WORLD
        from ronde.launch import hub_endpoint
        from ronde.missions.taskfile import load_mission
        from ronde.run import RobotRun, RunSpec
        from ronde.sim.script import load_world

        level = options.console_level(verbose, quiet)
        if mission is None and world is None:
            world = DEMO_WORLD
        places = places or DEMO_BUILDING
        building = options.network(places)
        mission = mission or DEMO_MISSION
        start = options.mission_start(places, building, start)
        tasks = load_mission(mission, building)
        if world is not None:
            load_world(world, building)  # refused here, before a single process starts
        if rules:
            from ronde.supervisor.rulebase import RuleBase

            RuleBase(tuple(rules))  # a rule file CLIPS refuses, too
        if calibration is not None:
            from ronde.calibration import load_calibration

            load_calibration(calibration)  # and a calibration file the vehicle would refuse
            calibration = calibration.resolve()
        hub = hub_endpoint(listen)
        tls = options.tls(secure, hub, tls_ca, tls_cert, tls_key)
        robots = (RobotRun(robot, start, tasks, mission.resolve(), calibration),)
        spec = RunSpec(
            places=places.resolve(),
            network=building,
            robots=robots,
            out=options.out_folder(out_dir),
            seed=seed,
            realtime=realtime,
            rules=tuple(r.resolve() for r in rules or ()),
            world=world.resolve() if world else None,
            listen=hub,
            foxglove=options.foxglove_port(foxglove),
            secure=secure,
            tls=tls,
        )
    judged = fly(spec, explain, level)
    if not all(v.success for verdicts in judged.values() for v in verdicts):
        raise typer.Exit(FAILED)


def fly(spec: RunSpec, explain: bool, level: Level) -> dict[str, list[Verdict]]:
    """Run with the progress display and the events `level` tells, then write and print the
    report; every robot's verdicts."""
    from ronde.cli.console import TOLD, RunConsole
    from ronde.drawer import Drawer
    from ronde.missions.planner import Infeasible
    from ronde.run import Interrupted
    from ronde.run import run as run_mission

    if level is not Level.quiet:
        watch = "ronde watch" + ("" if spec.listen == HUB_ENDPOINT else f" --connect {spec.listen}")
        hub = escape(str(spec.listen))
        if spec.secure:
            watch = f"ronde watch --zenoh-config {spec.out / 'secure' / 'viewer.json5'}"
        out.print(f"listening on {hub}: [bold]{escape(watch)}[/bold] shows the events")
        if spec.foxglove is not None:
            out.print(f"Foxglove: open the connection [bold]ws://127.0.0.1:{spec.foxglove}[/bold]")
    missions = {robot.name: robot.mission for robot in spec.robots}
    with Drawer(spec) as drawer:  # run.png, drawn beside the run (ronde.drawer)

        def progress(t: float, end: float) -> None:
            drawer.progress(t)
            console.progress(t, end)

        with RunConsole(out, level, missions) as console:
            try:
                result = run_mission(
                    spec,
                    console.heard,
                    progress,
                    explain,
                    on_planned=drawer.start,
                    told=TOLD if level is not Level.quiet else (),
                    on_ended=drawer.ended,
                )
            except Infeasible as exc:
                for reason in exc.reasons:
                    errors.print(f"[red]infeasible[/red]: {escape(reason)}")
                raise typer.Exit(INFEASIBLE) from None
            except Interrupted as exc:
                _tell_interrupted(exc, spec.out)
                raise typer.Exit(128 + exc.signum) from None
        from ronde.report import write_report

        return write_report(result, out, drawer)


def _tell_interrupted(interrupted: Interrupted, out_dir: Path) -> None:
    """Say on stderr what an interrupted run stopped and what it left, and where."""
    from ronde.missions.times import format_time

    name = signal.Signals(interrupted.signum).name
    nodes = ", ".join(interrupted.exits) or "none"
    errors.print(
        f"[red]interrupted[/red] by {name} at sim {format_time(interrupted.t)}: stopped the"
        f" nodes {escape(nodes)}; no report or picture written"
    )
    if not interrupted.left:
        errors.print(f"left no files in {escape(str(out_dir))}")
        return
    left = ", ".join(str(path.relative_to(out_dir)) for path in interrupted.left)
    errors.print(f"left in {escape(str(out_dir))}: {escape(left)}")


def _outcomes(found: Scenario, seed: int, spec: RunSpec, explain: bool, level: Level) -> list[dict]:
    """Fly one seed of a scenario: every task's outcome, as plain data."""
    from ronde.flight import judged

    verdicts = fly(spec, explain, level)
    report = json.loads((spec.out / "report.json").read_text())
    return [dataclasses.asdict(o) for o in judged(found, seed, verdicts, report)]


@app.command()
def scenario(
    file: Annotated[Path, typer.Argument(help="Scenario file (YAML).")],
    out_dir: Annotated[Path, typer.Option("--out", help="Where the runs' files go.")] = Path(
        "out/scenario"
    ),
    explain: options.Explain = False,
    listen: options.RunListen = None,
    verbose: options.Verbose = False,
    quiet: options.Quiet = False,
) -> None:
    """Run a scenario once per seed; exit 1 when a verdict differs from the expected one."""
    from dataclasses import replace

    from ronde.flight import Outcome, planned, scenario_runs
    from ronde.launch import hub_endpoint, in_child
    from ronde.scenario import load_scenario

    level = options.console_level(verbose, quiet)
    with starting():
        found = load_scenario(file)
    mismatches = []
    hub = hub_endpoint(listen)
    for seed, spec in scenario_runs(found, options.out_folder(out_dir)).items():
        spec = replace(spec, listen=hub)
        out.print(f"[bold]{escape(found.name)}[/bold], seed {seed}")
        outcomes = planned(found, spec)
        if outcomes is None:
            # flown by a child forked from here, as `ronde run` would fly it: its nodes are
            # forked in turn, before any zenoh session (this process opens none)
            flight = functools.partial(_outcomes, found, seed, spec, explain, level)
            code, told = in_child(flight)
            if code:
                raise typer.Exit(code)
            outcomes = [Outcome(**outcome) for outcome in told]
        for outcome in outcomes:
            if outcome.as_expected and outcome.task is None:
                out.print(f"refused as expected: {escape(outcome.detail)}")
        mismatches += [outcome for outcome in outcomes if not outcome.as_expected]
    for mismatch in mismatches:
        out.print(f"[red]mismatch[/red]: {escape(str(mismatch))}", soft_wrap=True)
    if mismatches:
        raise typer.Exit(FAILED)
    out.print(f"{escape(found.name)}: every verdict as expected over {len(found.seeds)} seed(s)")
