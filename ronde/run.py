"""`ronde run`: a mission planned, then flown by separate node processes on loopback zenoh.

For each robot the run starts `sim`, `vehicle`, `perception` and `supervisor` in that
robot's namespace, all in lockstep with that robot's sim, on the run's own zenoh endpoint
(the nodes find each other through it). Each sim records its robot's traffic; the run
process follows the sims' clocks and the supervisors' events, stops when every mission has
finished or the time is up, and then reads the recordings back: they become `run.mcap`
(one JSON channel per key) and the logs the verdicts and pictures are made from. The plan a
report gives is the one each supervisor announced on `supervisor/plan`; the run plans only
to refuse an infeasible mission before a process starts and to know how long to wait. What
the run flies is described in its `run.json` (ronde.runfile), which the sims attach to the
recordings and the run answers on each robot's `run/description`.
"""

from __future__ import annotations

import json
import queue
import signal
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import msgspec
import zenoh

from ronde import wire
from ronde.bus import ANY_LOOPBACK, hub_options, open_session
from ronde.launch import Launch
from ronde.missions.planner import Infeasible, Plan, plan_mission
from ronde.missions.taskfile import Mission, check_against
from ronde.places.graph import build_graph
from ronde.places.model import PlaceNetwork
from ronde.recording import merge_recordings, read_recording
from ronde.runfile import NAME, describe

NODES = ("vehicle", "perception", "supervisor")
GRACE = 120.0  # sim s allowed beyond the plan's duration before a run is stopped
POLL = 0.02  # s between two looks at the sims' clocks
FILE_TIMES = 1.0  # s: how much earlier than the clock a file's time may be (it is coarser)
FILED = {  # what the run reads back from the recordings
    wire.Clock,
    wire.Truth,
    wire.Pose,
    wire.SimEvent,
    wire.SupervisorEvent,
    wire.Alarm,
    wire.PerceptionEvent,
    wire.MissionPlan,
}


@dataclass(frozen=True)
class RobotRun:
    """One robot of a run: its namespace, start place and mission."""

    name: str
    start: str
    mission: Mission
    mission_file: Path
    calibration: Path | None = None  # its vehicle's calibration file


@dataclass(frozen=True)
class RunSpec:
    places: Path
    network: PlaceNetwork
    robots: tuple[RobotRun, ...]
    out: Path
    seed: int = 0
    realtime: float | None = None
    rules: tuple[Path, ...] = ()
    world: Path | None = None
    timeout: float | None = None  # sim s; default: the longest plan plus GRACE
    listen: str | None = None  # the run's zenoh endpoint; default: a free loopback port


@dataclass
class RobotLog:
    """What the network said about one robot."""

    truths: list[wire.Truth] = field(default_factory=list)
    poses: list[wire.Pose] = field(default_factory=list)
    sim_events: list[wire.SimEvent] = field(default_factory=list)
    events: list[wire.SupervisorEvent] = field(default_factory=list)
    alarms: list[wire.Alarm] = field(default_factory=list)
    percepts: list[wire.PerceptionEvent] = field(default_factory=list)
    plan: wire.MissionPlan | None = None  # as the supervisor announced it
    t: float = 0.0
    finished: bool = False


class Interrupted(Exception):
    """A run stopped by SIGINT or SIGTERM: the signal, the sim time it came at, the nodes
    stopped (name: exit code) and the files the run wrote before it."""

    def __init__(self, signum: int, t: float, exits: dict[str, int], left: list[Path]) -> None:
        self.signum, self.t, self.exits, self.left = signum, t, exits, left
        super().__init__(f"{signal.Signals(signum).name} at sim {t:.1f} s")


@dataclass
class RunResult:
    spec: RunSpec
    logs: dict[str, RobotLog]
    wall: float | None  # None: not measured (a run judged again from its recording)
    exits: dict[str, int]
    stopped_by: str
    explain: dict[str, list[str]] = field(default_factory=dict)


def plan_robots(spec: RunSpec) -> dict[str, Plan]:
    """Every robot's plan; Infeasible with every reason of every robot when one fails."""
    graph = build_graph(spec.network)
    plans, reasons = {}, []
    for robot in spec.robots:
        check_against(robot.mission, spec.network)
        try:
            plans[robot.name] = plan_mission(robot.mission, spec.network, graph, robot.start)
        except Infeasible as exc:
            prefix = f"{robot.name}: " if len(spec.robots) > 1 else ""
            reasons += [prefix + reason for reason in exc.reasons]
    if reasons:
        raise Infeasible(reasons)
    return plans


def _file_message(log: RobotLog, message: msgspec.Struct) -> None:
    match message:
        case wire.Clock():
            log.t = max(log.t, message.t)
        case wire.Truth():
            log.truths.append(message)
        case wire.Pose():
            log.poses.append(message)
        case wire.SimEvent():
            log.sim_events.append(message)
        case wire.SupervisorEvent():
            log.events.append(message)
            log.finished = log.finished or message.kind == "mission-finished"
        case wire.Alarm():
            log.alarms.append(message)
        case wire.PerceptionEvent():
            log.percepts.append(message)
        case wire.MissionPlan():
            log.plan = message


def read_logs(path: Path, robots: list[str]) -> dict[str, RobotLog]:
    """What a recording says about each robot; an unreadable sample is skipped."""
    logs = {name: RobotLog() for name in robots}
    if not path.exists():
        return logs
    for key, payload, _ in read_recording(path):
        kind = wire.topic_type(key)
        log = logs.get(key.split("/")[1])
        if kind in FILED and log is not None:
            try:
                _file_message(log, wire.decode(payload, kind))
            except wire.WireError:
                continue
    return logs


class Progress:
    """The sims' clocks (asked for, not subscribed to: a subscriber would cost every tick a
    delivery) and the supervisors' events as they come."""

    def __init__(self, session: zenoh.Session, robots: list[str]) -> None:
        self.session = session
        self.t = {name: 0.0 for name in robots}
        self.finished: set[str] = set()
        self.events: queue.SimpleQueue[tuple[str, bytes]] = queue.SimpleQueue()
        self._status = wire.encode(wire.LockstepRequest(op="status", node="run"))
        self._subscriber = session.declare_subscriber(
            f"{wire.ROOT}/*/supervisor/events",
            lambda s: self.events.put((str(s.key_expr), s.payload.to_bytes())),
        )

    def ask(self, timeout: float = 0.25) -> None:
        """Every sim's time, kept where a sim does not answer."""
        for name in self.t:
            for reply in self.session.get(
                wire.Keys(name).lockstep, payload=self._status, timeout=timeout
            ):
                if reply.ok is None:
                    continue
                answer = wire.decode(reply.ok.payload.to_bytes(), wire.Reply)
                if answer.ok and answer.t is not None:
                    self.t[name] = max(self.t[name], answer.t)

    def news(self, wait: float) -> list[tuple[str, wire.SupervisorEvent]]:
        """The supervisor events that came, waiting up to `wait` s for the first."""
        found = []
        try:
            key, payload = self.events.get(timeout=wait)
            while True:
                robot = key.split("/")[1]
                if robot in self.t:
                    event = wire.decode(payload, wire.SupervisorEvent)
                    found.append((robot, event))
                    self.t[robot] = max(self.t[robot], event.t)
                    if event.kind == "mission-finished":
                        self.finished.add(robot)
                key, payload = self.events.get_nowait()
        except queue.Empty:
            return found

    def close(self) -> None:
        self._subscriber.undeclare()


def _node_args(spec: RunSpec, robot: RobotRun, index: int, record: Path) -> dict[str, list[str]]:
    common = ["--robot", robot.name]
    sim = ["sim", "--places", str(spec.places), "--start", robot.start]
    sim += ["--seed", str(spec.seed + index), "--record", str(record), *common]
    sim += ["--attach", str((spec.out / NAME).resolve())]
    for node in NODES:
        sim += ["--expect", node]
    if spec.realtime is not None:
        sim += ["--realtime", str(spec.realtime)]
    if spec.world is not None:
        sim += ["--world", str(spec.world)]
    sim += ["--listen", ANY_LOOPBACK]
    supervisor = ["supervisor", "--places", str(spec.places), "--start", robot.start]
    supervisor += ["--mission", str(robot.mission_file), *common]
    for rules in spec.rules:
        supervisor += ["--rules", str(rules)]
    vehicle = ["vehicle", *common]
    if robot.calibration is not None:
        vehicle += ["--calibration", str(robot.calibration)]
    return {
        "sim": sim,
        "vehicle": vehicle,
        "perception": ["perception", "--places", str(spec.places), *common],
        "supervisor": supervisor,
    }


def _status(session: zenoh.Session, robot: str) -> list[str]:
    """The supervisor's explanation of the goals it did not dispatch."""
    for reply in session.get(wire.Keys(robot).mission, payload=b"status", timeout=2.0):
        if reply.ok is not None:
            return list(json.loads(reply.ok.payload.to_bytes()).get("explain", []))
    return ["no answer from the supervisor"]


def run(
    spec: RunSpec,
    on_event: Callable[[str, wire.SupervisorEvent], None] = lambda robot, event: None,
    on_progress: Callable[[float, float], None] = lambda t, end: None,
    explain: bool = False,
) -> RunResult:
    """Plan (to refuse an infeasible mission before a process starts, and to know how long
    to wait), start the nodes, follow them until every mission finished or the time is up;
    then read what each sim recorded into `run.mcap` and the robots' logs, the plan each
    supervisor announced among them. A SIGINT or SIGTERM stops the nodes and raises
    Interrupted, saying what the run left."""
    plans = plan_robots(spec)
    end = max(
        [plan.duration for plan in plans.values()]
        + [task.window.end for robot in spec.robots for task in robot.mission.tasks]
    )
    deadline = spec.timeout if spec.timeout is not None else end + GRACE
    spec.out.mkdir(parents=True, exist_ok=True)
    names = [robot.name for robot in spec.robots]
    records = {name: (spec.out / "logs" / f"{name}.mcap").resolve() for name in names}
    description = wire.encode(describe(spec))
    (spec.out / NAME).write_bytes(description)
    started, written = time.monotonic(), time.time() - FILE_TIMES
    explained: dict[str, list[str]] = {}
    terminated = threading.Event()  # a SIGINT or SIGTERM to the run: stop the nodes too
    caught: list[int] = []

    def on_signal(signum: int, frame: object) -> None:
        caught.append(signum)
        terminated.set()

    previous = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    t = 0.0
    try:
        with Launch(spec.listen, log_dir=spec.out / "logs") as launch:
            with open_session(hub_options(listen=(launch.hub,))) as session:
                for name in names:  # for a recorder that joins
                    session.declare_queryable(
                        wire.Keys(name).run, lambda query: query.reply(query.key_expr, description)
                    )
                progress = Progress(session, names)
                try:
                    for index, robot in enumerate(spec.robots):
                        args = _node_args(spec, robot, index, records[robot.name])
                        for node, node_args in args.items():
                            launch.start(f"{robot.name}-{node}", node_args)
                    stopped_by = _follow(
                        launch, progress, deadline, terminated, on_event, on_progress
                    )
                    if explain and not terminated.is_set():
                        explained = {name: _status(session, name) for name in names}
                finally:
                    progress.close()
                    t = min(progress.t.values())
            exits = launch.stop()
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    if caught:
        left = [path for path in sorted(spec.out.rglob("*")) if _written_since(path, written)]
        raise Interrupted(caught[0], t, exits, left)
    _gather(list(records.values()), spec.out / "run.mcap")
    logs = read_logs(spec.out / "run.mcap", names)
    return RunResult(spec, logs, time.monotonic() - started, exits, stopped_by, explained)


def _follow(
    launch: Launch,
    progress: Progress,
    deadline: float,
    terminated: threading.Event,
    on_event: Callable[[str, wire.SupervisorEvent], None],
    on_progress: Callable[[float, float], None],
) -> str:
    """Tell the events and the sim time as they come, until every mission has finished,
    the time is up, a node exits or the run is terminated; which of those stopped it."""
    while not terminated.is_set():
        for name, event in progress.news(POLL):
            on_event(name, event)
        progress.ask()
        t = min(progress.t.values())
        on_progress(t, deadline)
        if progress.finished >= set(progress.t):  # every goal is over
            return "finished"
        if t >= deadline:
            return "deadline"
        if launch.failed():
            return "a node exited"
    return "terminated"


def _written_since(path: Path, since: float) -> bool:
    """Whether `path` is a file written to at or after the wall time `since`."""
    return path.is_file() and path.stat().st_mtime >= since


def _gather(records: list[Path], out: Path) -> None:
    """The robots' recordings as one run.mcap."""
    found = [path for path in records if path.exists()]
    if len(found) == 1:
        found[0].replace(out)
    elif found:
        merge_recordings(found, out)
        for path in found:
            path.unlink()
