"""Commands for the robot: `sim`, `vehicle`, `send`, `drive`, `calibrate`."""

from __future__ import annotations

import contextlib
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import msgspec
import typer
from rich.console import Console
from rich.table import Table

from ronde.angles import wrap
from ronde.bus import BusOptions, hub_options, peer_options
from ronde.cli import CommandError, app
from ronde.diagnostics import did_you_mean

if TYPE_CHECKING:
    from ronde.places.model import PlaceNetwork
    from ronde.wire import Pose, Truth

out = Console(highlight=False)

Robot = Annotated[str, typer.Option("--robot", help="Robot namespace: ronde/<robot>/...")]
Listen = Annotated[list[str] | None, typer.Option("--listen", help="Zenoh endpoint to listen on.")]
Connect = Annotated[list[str] | None, typer.Option("--connect", help="Zenoh endpoint to connect.")]
ZenohConfig = Annotated[
    Path | None, typer.Option("--zenoh-config", help="A JSON5 zenoh config file.")
]
Realtime = Annotated[
    float | None,
    typer.Option(
        "--realtime",
        flag_value=1.0,
        is_flag=False,
        metavar="[FACTOR]",
        help="Pace on the wall clock (default factor 1); lockstep otherwise.",
    ),
]
Timeout = Annotated[float, typer.Option(help="Seconds to wait for the reply.")]
Places = Annotated[
    Path | None, typer.Option("--places", help="Place network YAML (default: the demo).")
]


def _options(
    hub: bool, listen: list[str] | None, connect: list[str] | None, config: Path | None
) -> BusOptions:
    make = hub_options if hub else peer_options
    return make(tuple(listen or ()), tuple(connect or ()), config)


def _start_place(network: PlaceNetwork, start: str | None) -> str:
    start = start or next(iter(network.places))
    if start not in network.places:
        hint = did_you_mean(start, list(network.places))
        raise CommandError(f"--start: unknown place {start!r} in {network.name}{hint}")
    return start


def _network(places: Path | None) -> PlaceNetwork:
    from ronde.places.bundled import DEMO_BUILDING
    from ronde.places.load import load_network

    return load_network(places or DEMO_BUILDING)


@app.command()
def sim(
    places: Places = None,
    start: Annotated[str | None, typer.Option(help="Start place (default: the first).")] = None,
    seed: Annotated[int, typer.Option(min=0, help="Seed of every random draw.")] = 0,
    realtime: Realtime = None,
    expect: Annotated[
        list[str] | None,
        typer.Option(help="Nodes that must join before the clock starts (default: vehicle)."),
    ] = None,
    duration: Annotated[float | None, typer.Option(help="Stop after this many sim s.")] = None,
    sonars: Annotated[bool, typer.Option(help="Fire the sonar ring.")] = True,
    world: Annotated[
        Path | None, typer.Option(help="World script: timed doors, boxes and intruders.")
    ] = None,
    record: Annotated[
        Path | None, typer.Option(help="Record the robot's bus traffic into this MCAP file.")
    ] = None,
    robot: Robot = "r1",
    listen: Listen = None,
    connect: Connect = None,
    zenoh_config: ZenohConfig = None,
) -> None:
    """Run the simulated robot and its building (listens on the hub endpoint)."""
    from ronde.node import Node
    from ronde.recording import Recording
    from ronde.robot import RobotConfig
    from ronde.sim.core import SimConfig, SimCore, start_pose
    from ronde.sim.node import SimNode
    from ronde.sim.script import load_world

    if realtime is not None and not (math.isfinite(realtime) and realtime > 0):
        raise CommandError(f"--realtime: {realtime}, expected a positive factor")
    network = _network(places)
    try:
        pose = start_pose(network, start or next(iter(network.places)))
    except ValueError as exc:
        raise CommandError(f"--start: {exc}") from None
    config = SimConfig(sonars_on=sonars)
    core = SimCore(network, RobotConfig(), start=pose, seed=seed, config=config)
    if world is not None:
        core.schedule(load_world(world, network))
    expected = {"vehicle"} if expect is None else {e for e in expect if e}
    with contextlib.ExitStack() as stack:
        recording = None
        if record is not None:
            try:
                recording = stack.enter_context(Recording(record))
            except OSError as exc:
                raise CommandError(f"--record: cannot write {record}: {exc}") from None
        node = stack.enter_context(
            Node("sim", robot, _options(True, listen, connect, zenoh_config))
        )
        SimNode(node, core, expected, realtime, duration, recording=recording).run()


@app.command()
def vehicle(
    robot: Robot = "r1",
    listen: Listen = None,
    connect: Connect = None,
    zenoh_config: ZenohConfig = None,
) -> None:
    """Run the standard vehicle controller (connects to the hub endpoint)."""
    from ronde.node import Node
    from ronde.vehicle.core import VehicleCore
    from ronde.vehicle.node import VehicleNode

    with Node("vehicle", robot, _options(False, listen, connect, zenoh_config)) as node:
        VehicleNode(node, VehicleCore()).run()


@app.command()
def send(
    command: Annotated[str, typer.Argument(help='A vehicle command, e.g. "m 1.0, 0.3".')],
    timeout: Timeout = 2.0,
    robot: Robot = "r1",
    listen: Listen = None,
    connect: Connect = None,
    zenoh_config: ZenohConfig = None,
) -> None:
    """Send one text command to the vehicle and print its JSON reply on one line; exit 2
    when it is refused or none comes."""
    from ronde.node import Node
    from ronde.vehicle.client import NoAnswer, VehicleClient

    with Node("send", robot, _options(False, listen, connect, zenoh_config)) as node:
        answer = VehicleClient(node, timeout).send(command)
    if isinstance(answer, NoAnswer):
        raise CommandError(answer.error)
    print(json.dumps(msgspec.to_builtins(answer)))
    if not answer.ok:
        raise typer.Exit(2)


def _ask(key: str, text: str, timeout: float, options: BusOptions, who: str) -> None:
    """Query `key` with `text` until an answer comes or `timeout`; print the JSON reply on
    one line (machine-readable: no console wrapping); exit 2 unless it is ok."""
    import time

    import zenoh

    from ronde.bus import open_session

    deadline = time.monotonic() + timeout
    answers: list[zenoh.Sample] = []
    with open_session(options) as session:
        while not answers and time.monotonic() < deadline:  # a new session finds routes late
            remaining = max(deadline - time.monotonic(), 0.01)
            replies = session.get(key, payload=text.encode(), timeout=remaining)
            answers = [r.ok for r in replies if r.ok is not None]
            if not answers:
                time.sleep(0.05)
    if not answers:
        raise CommandError(f"no {who} answered on {key} within {timeout:g} s")
    reply = msgspec.json.decode(answers[0].payload.to_bytes())
    print(json.dumps(reply))
    if not reply.get("ok"):
        raise typer.Exit(2)


def _report(t: Truth, p: Pose) -> Table:
    table = Table(title="truth against estimate")
    for column in ("", "x (m)", "y (m)", "theta (deg)"):
        table.add_column(column, justify="right")
    table.add_row("truth", f"{t.x:.4f}", f"{t.y:.4f}", f"{math.degrees(t.theta):.3f}")
    table.add_row("estimate", f"{p.x:.4f}", f"{p.y:.4f}", f"{math.degrees(p.theta):.3f}")
    sigma = [math.sqrt(max(p.cov[i][i], 0.0)) for i in range(3)]
    table.add_row("1 sigma", f"{sigma[0]:.4f}", f"{sigma[1]:.4f}", f"{math.degrees(sigma[2]):.3f}")
    error = [t.x - p.x, t.y - p.y, wrap(t.theta - p.theta)]
    table.add_row("error", f"{error[0]:.4f}", f"{error[1]:.4f}", f"{math.degrees(error[2]):.3f}")
    return table


@app.command()
def drive(
    script: Annotated[
        str,
        typer.Option(
            help="Steps separated by ';', each run to completion; '&' joins commands of a step."
        ),
    ] = "m 4; t 180; m 2",
    places: Places = None,
    start: Annotated[str | None, typer.Option(help="Start place (default: the first).")] = None,
    seed: Annotated[int, typer.Option(min=0, help="Seed of the simulated world.")] = 0,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the final truth and estimate as JSON.")
    ] = False,
    robot: Robot = "r1",
) -> None:
    """Start sim and vehicle together, drive a script, print truth against estimate."""
    from ronde.driver import DriveError, ScriptDriver
    from ronde.launch import Launch
    from ronde.sim.core import start_pose
    from ronde.vehicle.protocol import reset_pos

    steps = [s.strip() for s in script.split(";") if s.strip()]
    if not steps:
        raise CommandError('--script: no commands; expected e.g. "m 4; t 180; m 2"')
    network = _network(places)
    start = start or next(iter(network.places))
    try:
        x, y, theta = start_pose(network, start)
    except ValueError as exc:
        raise CommandError(f"--start: {exc}") from None
    steps.insert(0, reset_pos((x, y, theta)))
    sim_args = ["sim", "--seed", str(seed), "--robot", robot]
    sim_args += ["--expect", "vehicle", "--expect", "driver"]
    if places is not None:
        sim_args += ["--places", str(places)]
    sim_args += ["--start", start]
    with Launch() as launch:
        launch.start("sim", sim_args, hub=True)
        launch.start("vehicle", ["vehicle", "--robot", robot])
        driver = ScriptDriver(peer_options(connect=(launch.hub,)), robot)
        try:
            result = driver.run(steps)
        except DriveError as exc:
            failed = launch.failed()
            raise CommandError(f"{exc}; processes exited: {failed or 'none'}") from None
    if result.truth is None or result.pose is None:
        raise CommandError("the sim published no truth")
    if as_json:
        out.print_json(
            data={
                "truth": msgspec.to_builtins(result.truth),
                "estimate": msgspec.to_builtins(result.pose),
            }
        )
        return
    for step in result.steps:
        out.print(
            f"[bold]{step.command}[/bold] -> {json.dumps(step.replies)}"
            f"  (t {step.sent_at:.2f} to {step.done_at:.2f} s)"
        )
    out.print(_report(result.truth, result.pose))


@app.command()
def calibrate(
    runs: Annotated[int, typer.Option(min=3, max=2000, help="Runs of each manoeuvre.")] = 100,
    imbalance: Annotated[
        float, typer.Option(help="The simulated wheels' radius imbalance (fraction).")
    ] = 0.0,
) -> None:
    """The paper's calibration runs in the simulator: a straight metre and a full turn."""
    from ronde.calibrate import calibrate as run
    from ronde.robot import RobotConfig
    from ronde.sim.core import SimConfig

    if not abs(imbalance) < 0.1:
        raise CommandError(f"--imbalance: {imbalance}, expected a fraction within (-0.1, 0.1)")
    robot = RobotConfig()
    sim = SimConfig(sonars_on=False, beacons_on=False, radius_imbalance=imbalance)
    found = run(robot, sim, runs)
    deg2 = math.degrees(1.0) ** 2
    table = Table(title=f"calibration over {runs} straight metres and {runs} full turns")
    for column in ("parameter", "calibrated", "± 1 s.e.", "simulated world", "unit"):
        table.add_column(column, justify="right")
    rows = [
        ("K", found.K, robot.metres_per_count, 1e6, "um per count"),
        ("wheel base", found.wheel_base, robot.wheel_base, 1.0, "m"),
        ("heading drift", found.drift, imbalance / robot.wheel_base, math.degrees(1), "deg per m"),
        ("k_s", found.k_s, sim.noise.k_s, 1e6, "mm^2 per m"),
        ("K_drift", found.k_drift, sim.noise.k_drift, deg2, "deg^2 per m"),
        ("K_rot", found.k_rot, sim.noise.k_rot, deg2 * 2 * math.pi, "deg^2 per turn"),
    ]
    for name, estimate, world, scale, unit in rows:
        table.add_row(
            name,
            f"{estimate.value * scale:.5g}",
            f"{estimate.error * scale:.2g}",
            f"{world * scale:.5g}",
            unit,
        )
    out.print(table)
