"""Commands on a network's traffic, live or recorded: `watch`, `view` and `record` join a
running network (the README's hub by default, where `ronde run` listens), `replay` publishes
a recording back as the hub, `report` judges a recorded run again."""

from __future__ import annotations

import signal
import sys
import threading
import time
from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer
from rich.console import Console, Group
from rich.live import Live
from rich.markup import escape

from ronde.cli import CommandError, app, errors, options

if TYPE_CHECKING:
    import zenoh

    from ronde.bus import BusOptions
    from ronde.tap import Tap
    from ronde.watch import Filter, Palette, Sample, Status

out = Console(highlight=False, soft_wrap=True)
STATUS_EVERY = 2.0  # wall s between two status lines of a robot, off a terminal
REFRESH = 0.25  # wall s between two looks at what was heard
FLUSH_EVERY = 1.0  # wall s between two flushes of a recording
ASK_TIMEOUT = 1.0  # s to wait for a run's description


def _stop_on_signals() -> threading.Event:
    """An event set by SIGINT or SIGTERM, which end the command cleanly."""
    stopping = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, frame: stopping.set())
    return stopping


def _where(bus: BusOptions, which: str = "connect") -> str:
    """The endpoints the session connects to (or listens on), the config file's if ronde's
    defaults gave way to them."""
    from ronde.bus import resolved

    return ", ".join(getattr(resolved(bus), which))


def _per_node(scopes: list[str], bus: BusOptions) -> list[str]:
    """The scopes, one per node prefix when the session proves credentials: a secure
    network's access control lets subscribers hear per node prefix only (ronde.access)."""
    from ronde.bus import authenticated
    from ronde.wire import by_node

    if not authenticated(bus):
        return scopes
    return [split for scope in scopes for split in by_node(scope)]


@app.command()
def watch(
    keyexpr: options.KeyExpr = None,
    robot: Annotated[
        list[str] | None, typer.Option("--robot", help="Show this robot only (repeat for more).")
    ] = None,
    node: Annotated[
        list[str] | None,
        typer.Option("--node", help="Show this node only: sim, vehicle, perception, supervisor."),
    ] = None,
    topic: Annotated[
        list[str] | None,
        typer.Option("--topic", help="Show this topic only (events, alarms, pose, ack, ...)."),
    ] = None,
    as_json: Annotated[
        bool, typer.Option("--json", help="One JSON object per sample: key, time, payload.")
    ] = False,
    listen: options.Listen = None,
    connect: options.Connect = None,
    zenoh_config: options.ZenohConfig = None,
) -> None:
    """Print a running network's events as they come, one line each, and a status line per
    robot; it waits for a run, and outlives it."""
    from ronde.bus import Refusal, open_session, peer_options
    from ronde.tap import Tap
    from ronde.watch import Filter, folded, read

    shown = Filter(frozenset(robot or ()), frozenset(node or ()), frozenset(topic or ()))
    scopes = options.key_expressions(keyexpr, shown.key_expressions())
    bus = peer_options(tuple(listen or ()), tuple(connect or ()), zenoh_config, eager=True)
    scopes = _per_node(scopes, bus)
    stopping = _stop_on_signals()
    with open_session(bus) as session:
        keep = None if as_json else (lambda key, payload: folded(read(key, payload)))
        tap = Tap(session, scopes, keep, Refusal(session, bus).check)
        errors.print(
            f"watching {escape(' '.join(scopes))} on {escape(_where(bus))}; Ctrl-C stops",
            style="dim",
        )
        try:
            if as_json:
                _print_json(tap, shown, stopping)
            else:
                _show(tap, shown, stopping)
        finally:
            tap.close()


def _print_json(tap: Tap, shown: Filter, stopping: threading.Event) -> None:
    from ronde.watch import json_line, read

    try:
        while not stopping.is_set():
            for key, payload, _ in tap.take(REFRESH):
                sample = read(key, payload)
                if shown.admits(sample.key):
                    sys.stdout.write(json_line(sample) + "\n")
            sys.stdout.flush()
    except BrokenPipeError:  # the reader went away (`| head`): so does the watcher
        sys.stdout = open("/dev/null", "w")  # noqa: SIM115  (for the flushes at exit)


def _show(tap: Tap, shown: Filter, stopping: threading.Event) -> None:
    from ronde.watch import Palette, Status

    palette, status = Palette(), Status()
    if not out.is_terminal:
        _show_plain(tap, shown, stopping, palette, status)
        return
    with Live(console=out, auto_refresh=False, transient=True) as live:
        while not stopping.is_set():
            _take(tap, shown, palette, status, live.console)
            live.update(Group(*status.lines(palette).values()), refresh=True)


def _show_plain(
    tap: Tap, shown: Filter, stopping: threading.Event, palette: Palette, status: Status
) -> None:
    """Off a terminal: the status lines printed every STATUS_EVERY s, when they changed."""
    told: dict[str, str] = {}
    next_status = time.monotonic() + STATUS_EVERY
    while not stopping.is_set():
        _take(tap, shown, palette, status, out)
        if time.monotonic() >= next_status:
            next_status += STATUS_EVERY
            for name, line in status.lines(palette).items():
                if told.get(name) != line.plain:
                    told[name] = line.plain
                    out.print(line)


def _take(tap: Tap, shown: Filter, palette: Palette, status: Status, console: Console) -> None:
    """Print the events heard, fold the rest into the status lines."""
    from ronde.watch import event_line, read

    for key, payload, _ in tap.take(REFRESH):
        sample = read(key, payload)
        if not shown.admits(sample.key):
            continue
        _fold(sample, status, console)
        line = event_line(sample, palette)
        if line is not None:
            console.print(line)
    for key, payload, _ in tap.latest():
        sample = read(key, payload)
        if shown.admits(sample.key):
            _fold(sample, status, console)


def _fold(sample: Sample, status: Status, console: Console) -> None:
    """Fold a sample into its robot's status line; say when it tells of a new run (a
    high-rate sample is as likely as an event to be the first of one)."""
    from rich.text import Text

    notice = status.update(sample)
    if notice is not None:
        console.print(Text(f"{sample.key.robot}: {notice}", style="bold"))


@app.command()
def view(
    port: Annotated[
        int,
        typer.Option(min=0, max=65535, help="The web page's port on localhost (0: any free one)."),
    ] = 8780,
    listen: options.Listen = None,
    connect: options.Connect = None,
    zenoh_config: options.ZenohConfig = None,
) -> None:
    """Serve a live web page of a running network on localhost: the building, each robot's
    true and estimated pose with its covariance ellipse, its sonar echoes and model, its
    places coloured by task status, the event log, and the clock's controls (pause, resume,
    speed) for a run or a replay; it waits for a run, and outlives it."""
    from ronde.bus import Refusal, open_session, peer_options
    from ronde.tap import Tap
    from ronde.view.node import Viewer, bind, kept_latest, scopes, serve

    bus = peer_options(tuple(listen or ()), tuple(connect or ()), zenoh_config, eager=True)
    heard = _per_node(scopes(), bus)
    stopping = _stop_on_signals()

    def ready(port: int) -> None:
        out.print(f"view: open http://127.0.0.1:{port}/", highlight=False)
        sys.stdout.flush()
        errors.print(f"viewing {escape(_where(bus))}; Ctrl-C stops", style="dim")

    try:
        server = bind(port)
    except OSError as exc:
        raise CommandError(f"--port: cannot serve on {port}: {exc.strerror or exc}") from None
    with open_session(bus) as session:
        tap = Tap(session, heard, kept_latest, Refusal(session, bus).check)
        try:
            serve(Viewer(session, stopping), server, tap, ready)
        finally:
            tap.close()


@app.command()
def record(
    keyexpr: options.KeyExpr = None,
    out_file: Annotated[Path, typer.Option("--out", help="The MCAP file to write.")] = Path(
        "out/record.mcap"
    ),
    listen: options.Listen = None,
    connect: options.Connect = None,
    zenoh_config: options.ZenohConfig = None,
) -> None:
    """Record a running network's traffic into an MCAP file until SIGINT or SIGTERM; the
    file is flushed every second, so a recorder killed leaves it readable to then."""
    from ronde.bus import Refusal, open_session, peer_options
    from ronde.recorder import Stamps
    from ronde.recording import Recording
    from ronde.runfile import MEDIA_TYPE, NAME
    from ronde.tap import Tap

    scopes = options.key_expressions(keyexpr, ["ronde/**"])
    bus = peer_options(tuple(listen or ()), tuple(connect or ()), zenoh_config, eager=True)
    scopes = _per_node(scopes, bus)
    stopping = _stop_on_signals()
    try:
        out_file.parent.mkdir(parents=True, exist_ok=True)
        recording = Recording(out_file)
    except OSError as exc:
        raise CommandError(f"--out: cannot write {out_file}: {exc.strerror or exc}") from None
    recording.flush()
    stamps = Stamps(recording.start)
    described: set[bytes] = set()
    count = 0
    with recording, open_session(bus) as session:
        tap = Tap(session, scopes, check=Refusal(session, bus).check)
        errors.print(
            f"recording {escape(' '.join(scopes))} on {escape(_where(bus))} into "
            f"{escape(str(out_file))}; Ctrl-C stops",
            style="dim",
        )
        flush = time.monotonic() + FLUSH_EVERY
        while True:
            stopped = stopping.is_set()
            if stopped:
                tap.close()
            for key, payload, heard in tap.take(0.0 if stopped else REFRESH):
                t, begins = stamps.stamp(key, payload, heard)
                recording.add(key, payload, t)
                count += 1
                if begins is not None:  # ask the run that just began what it flies
                    for description in _descriptions(session, begins) - described:
                        described.add(description)
                        recording.attach(NAME, description, MEDIA_TYPE)
            if stopped:
                break
            if time.monotonic() >= flush:
                recording.flush()
                flush = time.monotonic() + FLUSH_EVERY
    errors.print(f"recorded {count} messages into {escape(str(out_file))}")


def _descriptions(session: zenoh.Session, robot: str) -> set[bytes]:
    """What the run flying `robot` answers on its `run/description` (nothing: no run)."""
    from ronde.wire import Keys

    replies = session.get(Keys(robot).run, timeout=ASK_TIMEOUT)
    return {reply.ok.payload.to_bytes() for reply in replies if reply.ok is not None}


def _rate(text: str) -> float | None:
    """The rate of `--rate`: a positive factor; None (as fast as possible) for 0 or max."""
    if text == "max":
        return None
    try:
        rate = float(text)
    except ValueError:
        rate = float("nan")
    if not rate >= 0 or rate == float("inf"):
        raise CommandError(f"--rate: {text!r}, expected a positive factor, 0 or max")
    return rate or None


@app.command()
def replay(
    file: Annotated[
        Path, typer.Argument(help="A recording (MCAP): a run's run.mcap, or ronde record's.")
    ],
    rate: Annotated[
        str,
        typer.Option(help="Times the recorded pace (a run's: its sim time); 0 or max: at once."),
    ] = "1",
    wait: Annotated[
        bool, typer.Option(help="Wait for a subscriber (ronde watch, a viewer) before the first.")
    ] = True,
    listen: options.Listen = None,
    connect: options.Connect = None,
    zenoh_config: options.ZenohConfig = None,
    foxglove: options.Foxglove = None,
    verbose: options.Verbose = False,
    quiet: options.Quiet = False,
) -> None:
    """Publish a recording back onto zenoh with its timing, listening where `ronde run` does,
    so that `ronde watch` and viewers hear the run again; with --foxglove, show it on a live
    Foxglove WebSocket too. It tells the run's events and progress as `ronde run` did."""
    from ronde import wire
    from ronde.bus import hub_options, open_session
    from ronde.cli.console import RunConsole
    from ronde.rebuild import NotARun, described
    from ronde.rebuild import description as rebuilt_description
    from ronde.recording import RecordingError, check_recording, recording_start
    from ronde.replay import Replay

    pace = _rate(rate)
    level = options.console_level(verbose, quiet)
    port = options.foxglove_port(foxglove)
    try:
        check_recording(file)
    except RecordingError as exc:
        raise CommandError(str(exc)) from None
    try:
        spec = described(file, Path("."))
    except NotARun as exc:
        if port is not None:
            raise CommandError(f"--foxglove: {exc}") from None
        spec = None  # a recording of no run: its traffic alone
    missions = {robot.name: robot.mission for robot in spec.robots} if spec else {}
    end = max((t.window.end for m in missions.values() for t in m.tasks), default=0.0)
    bus = hub_options(tuple(listen or ()), tuple(connect or ()), zenoh_config)
    stopping = _stop_on_signals()
    live = None
    if port is not None and spec is not None:
        from ronde.foxglove.node import FoxgloveServer

        robots = [robot.name for robot in spec.robots]
        start = recording_start(file) or time.time_ns()
        live = FoxgloveServer(spec.network, robots, port, start)
        errors.print(f"Foxglove: open the connection [bold]ws://127.0.0.1:{live.port}[/bold]")
    told = {}
    if spec is not None:
        description = wire.encode(rebuilt_description(file))
        told = {wire.Keys(robot.name).run: description for robot in spec.robots}
    with open_session(bus) as session, RunConsole(out, level, missions) as console:
        replaying = Replay(session, file, pace, told)

        def heard(key: str, payload: bytes, t: float) -> None:
            console.heard(key, payload)
            console.progress(t, end)
            if live is not None:
                live.take(key, payload)

        try:
            where = escape(_where(bus, "listen"))
            if wait:
                waiting = "a subscriber" + (" or a Foxglove client" if live else "")
                errors.print(f"replaying {escape(str(file))} on {where}: waiting for {waiting}")
                if not replaying.wait_for_listener(stopping, live.subscribed if live else None):
                    return
            errors.print(f"replaying {escape(str(file))} on {where}", style="dim")
            sent = replaying.run(stopping, heard)
        finally:
            replaying.close()
            if live is not None:
                live.stop()
    errors.print(f"replayed {sent} messages from {escape(str(file))}")


@app.command()
def report(
    file: Annotated[
        Path, typer.Argument(help="A run's recording (its run.mcap, or ronde record's).")
    ],
    out_dir: Annotated[
        Path, typer.Option("--out", help="Where report.json and run.png go.")
    ] = Path("out/report"),
) -> None:
    """Judge a recorded run again, from the recording alone: write its report.json and run.png,
    print the verdicts; exit 0 if and only if every task succeeded."""
    from ronde.cli.run import FAILED
    from ronde.rebuild import NotARun, rebuild
    from ronde.recording import RecordingError, check_recording
    from ronde.report import write_report

    try:
        check_recording(file)
        result = rebuild(file, out_dir)
    except (RecordingError, NotARun) as exc:
        raise CommandError(str(exc)) from None
    options.out_folder(out_dir)
    judged = write_report(result, out)
    if not all(v.success for verdicts in judged.values() for v in verdicts):
        raise typer.Exit(FAILED)
