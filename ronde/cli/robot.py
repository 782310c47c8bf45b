"""Commands for the robot: `sim`, `vehicle`, `send`, `drive`, `calibrate`."""

from __future__ import annotations

import contextlib
import functools
import json
import math
import mimetypes
from enum import StrEnum
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import msgspec
import typer
from rich.console import Console
from rich.table import Table

from ronde.angles import wrap
from ronde.bus import peer_options
from ronde.cli import CommandError, app, options

if TYPE_CHECKING:
    from ronde.wire import Pose, Truth

out = Console(highlight=False)


class Hosting(StrEnum):
    """Who runs a simulated robot's vehicle controller."""

    hosted = "hosted"  # the sim, once per tick
    external = "external"  # a stand-alone `ronde vehicle`, over encoders and motors


@app.command()
@options.node_options
def sim(
    node: options.NodeOptions,
    places: options.Places = None,
    start: options.Start = None,
    seed: options.Seed = 0,
    realtime: options.Realtime = None,
    expect: Annotated[
        list[str] | None,
        typer.Option(
            help="Nodes that must join before the clock starts (default: none, or the "
            "vehicle when external)."
        ),
    ] = None,
    duration: Annotated[float | None, typer.Option(help="Stop after this many sim s.")] = None,
    sonars: Annotated[bool, typer.Option(help="Fire the sonar ring.")] = True,
    world: options.World = None,
    record: Annotated[
        Path | None, typer.Option(help="Record the robot's bus traffic into this MCAP file.")
    ] = None,
    attach: Annotated[
        list[Path] | None, typer.Option(help="A file the recording carries (a run's run.json).")
    ] = None,
    vehicle: Annotated[
        Hosting,
        typer.Option(
            help="hosted: the sim runs the vehicle controller; external: a stand-alone "
            "`ronde vehicle` does, over encoders and motors."
        ),
    ] = Hosting.hosted,
    calibration: options.CalibrationFile = None,
) -> None:
    """Run the simulated robot and its building, its vehicle controller hosted (listens on
    the hub endpoint)."""
    from ronde.foxglove.scene import Scene
    from ronde.recording import Recording
    from ronde.sim.core import SimConfig
    from ronde.sim.node import serve, simulated
    from ronde.sim.script import load_world

    if realtime is not None and not (math.isfinite(realtime) and realtime > 0):
        raise CommandError(f"--realtime: {realtime}, expected a positive factor")
    if calibration is not None and vehicle is Hosting.external:
        raise CommandError("--calibration: give it to the stand-alone `ronde vehicle`")
    building = options.network(places)
    script = load_world(world, building) if world is not None else None
    if expect is None:
        expected = {"vehicle"} if vehicle is Hosting.external else set()
    else:
        expected = {e for e in expect if e}
    found = None
    if calibration is not None:
        from ronde.calibration import load_calibration

        found = load_calibration(calibration)
    robot = (node.robot, start or next(iter(building.places)), found)
    hosted, config = vehicle is Hosting.hosted, SimConfig(sonars_on=sonars)
    try:
        robots = simulated(building, [robot], seed, script, hosted, expected, config)
    except ValueError as exc:
        raise CommandError(f"--start: {exc}") from None
    if attach and record is None:
        raise CommandError("--attach: give --record too: files are attached to a recording")
    attached = [(path, _read(path)) for path in attach or ()]
    with contextlib.ExitStack() as stack:
        recording = None
        if record is not None:
            try:
                scene = functools.partial(Scene, building)  # Foxglove's messages beside ronde's
                recording = stack.enter_context(Recording(record, beside=scene))
            except OSError as exc:
                raise CommandError(f"--record: cannot write {record}: {exc}") from None
            for path, data in attached:
                media_type = mimetypes.guess_type(path)[0] or "application/octet-stream"
                recording.attach(str(path), data, media_type)
        serve(robots, node.bus(hub=True), realtime, duration, recording)


def _read(path: Path) -> bytes:
    try:
        return path.read_bytes()
    except OSError as exc:
        raise CommandError(f"--attach: cannot read {path}: {exc.strerror or exc}") from None


@app.command()
@options.node_options
def vehicle(node: options.NodeOptions, calibration: options.CalibrationFile = None) -> None:
    """Run the standard vehicle controller (connects to the hub endpoint)."""
    from ronde.node import Node
    from ronde.vehicle.core import VehicleCore
    from ronde.vehicle.node import VehicleNode

    found = None
    if calibration is not None:
        from ronde.calibration import load_calibration

        found = load_calibration(calibration)
    with Node("vehicle", node.robot, node.bus()) as bus:
        VehicleNode(bus, VehicleCore(calibration=found)).run()


@app.command()
@options.node_options
def send(
    node: options.NodeOptions,
    command: Annotated[str, typer.Argument(help='A vehicle command, e.g. "m 1.0, 0.3".')],
    timeout: options.Timeout = 2.0,
) -> None:
    """Send one text command to the vehicle and print its JSON reply on one line; exit 2
    when it is refused or none comes."""
    from ronde.bus import linked, unlinked
    from ronde.node import Node
    from ronde.secure import unanswered
    from ronde.vehicle.client import NoAnswer, VehicleClient

    with Node("send", node.robot, node.bus(), says_counts=False) as bus:
        answer = VehicleClient(bus, timeout).send(command)
        alone = bus.session is not None and not linked(bus.session)
    if isinstance(answer, NoAnswer):
        why = (
            f"; linked to nothing: {unlinked(node.bus())}"
            if alone
            else unanswered(node.keys().cmd, node.zenoh_config)
        )
        raise CommandError(answer.error + why)
    print(json.dumps(msgspec.to_builtins(answer)))
    if not answer.ok:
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
    places: options.Places = None,
    start: options.Start = None,
    seed: options.Seed = 0,
    as_json: Annotated[
        bool, typer.Option("--json", help="Print the final truth and estimate as JSON.")
    ] = False,
    robot: options.Robot = "r1",
) -> None:
    """Start the sim (hosting the vehicle controller), drive a script, print truth against
    estimate."""
    from ronde.driver import DriveError, ScriptDriver
    from ronde.launch import Launch
    from ronde.sim.core import start_pose
    from ronde.vehicle.protocol import reset_pos

    steps = [s.strip() for s in script.split(";") if s.strip()]
    if not steps:
        raise CommandError('--script: no commands; expected e.g. "m 4; t 180; m 2"')
    building = options.network(places)
    start = start or next(iter(building.places))
    try:
        x, y, theta = start_pose(building, start)
    except ValueError as exc:
        raise CommandError(f"--start: {exc}") from None
    steps.insert(0, reset_pos((x, y, theta)))
    sim_args = ["sim", "--seed", str(seed), "--robot", robot, "--expect", "driver"]
    if places is not None:
        sim_args += ["--places", str(places)]
    sim_args += ["--start", start]
    with Launch() as launch:
        launch.start("sim", sim_args, hub=True)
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
    seed: options.Seed = 0,
    distance: Annotated[
        float, typer.Option(min=10.0, max=100_000.0, help="Metres driven straight.")
    ] = 600.0,
    turns: Annotated[
        float, typer.Option(min=1.0, max=10_000.0, help="Full turns on the spot.")
    ] = 20.0,
    horizon: Annotated[
        float,
        typer.Option(
            min=0.0, help="Metres between two position fixes that the noise rates must cover."
        ),
    ] = 30.0,
    out_file: Annotated[
        Path | None, typer.Option("--out", help="Write the calibration file (YAML) here.")
    ] = None,
) -> None:
    """The paper's calibration runs on a simulated robot: drive it straight and spin it on
    the spot, print what its wheels do against what the simulation built, write the file
    that `ronde vehicle --calibration` and `ronde run --calibration` take."""
    from ronde.calibrate import HORIZON_ROTATION, SIM
    from ronde.calibrate import calibrate as measure
    from ronde.calibration import dump_calibration
    from ronde.robot import RobotConfig
    from ronde.sim.drive import filter_form

    if out_file is not None and not out_file.parent.is_dir():
        raise CommandError(f"--out: {out_file.parent} is not a folder")
    robot = RobotConfig()
    found = measure(robot, seed, distance=distance, turns=turns, horizon=horizon)
    truth = found.truth
    world = filter_form(SIM.slip, truth.wheel_base)
    deg2 = math.degrees(1.0) ** 2
    table = Table(
        title=f"robot {seed}: {found.distance:.0f} m straight, {turns:g} turns on the spot"
    )
    for column in ("parameter", "calibrated", "± 1 s.e.", "simulated robot", "unit"):
        table.add_column(column, justify="right")
    rows = [
        ("K", found.K, found.true_K, 1e6, "um per count"),
        ("imbalance", found.imbalance, truth.imbalance, 100.0, "%"),
        ("wheel base", found.wheel_base, truth.wheel_base, 1.0, "m"),
        ("k_s", found.k_s, world.k_s, 1e6, "mm^2 per m"),
        ("k_pivot", found.k_pivot, world.k_pivot, 1e6, "mm^2 per rad"),
        ("K_drift", found.k_drift, world.k_drift, deg2, "deg^2 per m"),
        ("K_rot", found.k_rot, world.k_rot, deg2 * 2 * math.pi, "deg^2 per turn"),
    ]
    for name, estimate, simulated, scale, unit in rows:
        table.add_row(
            name,
            f"{estimate.value * scale:.5g}",
            f"{estimate.error * scale:.2g}",
            f"{simulated * scale:.5g}",
            unit,
        )
    out.print(table)
    cover = 100 * horizon / found.distance
    cover_rot = 100 * HORIZON_ROTATION / found.rotation
    out.print(
        f"noise rates for the filter: k_s and K_drift {cover:.1f} % and K_rot {cover_rot:.1f} %"
        f" above those measured, covering what calibration leaves over {horizon:g} m and one"
        " turn between two position fixes"
    )
    if out_file is not None:
        try:
            out_file.write_text(dump_calibration(found.calibration()))
        except OSError as exc:
            raise CommandError(f"--out: cannot write {out_file}: {exc.strerror or exc}") from None
        out.print(f"wrote {out_file}")
