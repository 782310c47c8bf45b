"""`ronde run`: a mission planned, then flown by separate node processes on loopback zenoh.

For each robot the run starts `sim`, `vehicle`, `perception` and `supervisor` in that
robot's namespace, all in lockstep with that robot's sim. The run process itself records
every sample on the network into MCAP (one JSON channel per key), follows the sim clocks
and the supervisors' events, and stops when every mission has finished or the time is up.
"""

from __future__ import annotations

import json
import queue
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import msgspec
import zenoh
from mcap.writer import Writer

from ronde import wire
from ronde.bus import open_session, peer_options
from ronde.launch import Launch
from ronde.places.graph import build_graph
from ronde.places.model import PlaceNetwork
from ronde.places.planner import Infeasible, Plan, plan_mission
from ronde.supervisor.mission import Mission, check_against

NODES = ("vehicle", "perception", "supervisor")
GRACE = 120.0  # sim s allowed beyond the plan's duration before a run is stopped
RECORD_EVERY = 25  # ticks: the recorder holds the sim back every 2 s at most
FILED = {  # what the run reads while it records; the rest is only written (stamped by the clock)
    wire.Clock,
    wire.Truth,
    wire.Pose,
    wire.SimEvent,
    wire.SupervisorEvent,
    wire.Alarm,
    wire.PerceptionEvent,
}


@dataclass(frozen=True)
class RobotRun:
    """One robot of a run: its namespace, start place and mission."""

    name: str
    start: str
    mission: Mission
    mission_file: Path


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


@dataclass
class RobotLog:
    """What the network said about one robot."""

    truths: list[wire.Truth] = field(default_factory=list)
    poses: list[wire.Pose] = field(default_factory=list)
    sim_events: list[wire.SimEvent] = field(default_factory=list)
    events: list[wire.SupervisorEvent] = field(default_factory=list)
    alarms: list[wire.Alarm] = field(default_factory=list)
    percepts: list[wire.PerceptionEvent] = field(default_factory=list)
    t: float = 0.0
    finished: bool = False


@dataclass
class RunResult:
    spec: RunSpec
    plans: dict[str, Plan]
    logs: dict[str, RobotLog]
    wall: float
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


class Recorder:
    """Every sample on ronde/** into an MCAP file, and the robots' logs.

    It is a lockstep member of every robot's sim, acknowledging every RECORD_EVERY-th
    tick: no sim starts before the recorder hears it, nor runs far ahead of it.
    """

    def __init__(self, path: Path, robots: list[str]) -> None:
        self.samples: queue.SimpleQueue[tuple[str, bytes]] = queue.SimpleQueue()
        self.logs = {name: RobotLog() for name in robots}
        self._file = path.open("wb")
        self._writer = Writer(self._file)
        self._writer.start(profile="", library="ronde")
        self._channels: dict[str, int] = {}
        self._schemas: dict[type, int] = {}
        self._sequence = 0
        self.session: zenoh.Session | None = None

    def join(self, session: zenoh.Session, stopped: Callable[[], dict[str, int]]) -> None:
        """Join every robot's lockstep, retrying until each sim answers or a node exits."""
        self.session = session
        request = wire.encode(wire.LockstepRequest(op="join", node="recorder", every=RECORD_EVERY))
        waiting = set(self.logs)
        while waiting and not stopped():
            for robot in sorted(waiting):
                for reply in session.get(wire.Keys(robot).lockstep, payload=request, timeout=0.25):
                    if (
                        reply.ok is not None
                        and wire.decode(reply.ok.payload.to_bytes(), wire.Reply).ok
                    ):
                        waiting.discard(robot)
            time.sleep(0.05)

    def _ack(self, robot: str, clock: wire.Clock) -> None:
        if self.session is not None and clock.tick % RECORD_EVERY == 0:
            ack = wire.Ack(node="recorder", tick=clock.tick)
            self.session.put(wire.Keys(robot).ack("recorder"), wire.encode(ack))

    def on_sample(self, sample: zenoh.Sample) -> None:
        self.samples.put((str(sample.key_expr), sample.payload.to_bytes()))

    def _channel(self, key: str, kind: type | None) -> int:
        channel = self._channels.get(key)
        if channel is None:
            schema = 0
            if kind is not None:
                schema = self._schemas.get(kind, 0)
                if not schema:
                    data = msgspec.json.encode(msgspec.json.schema(kind))
                    schema = self._writer.register_schema(kind.__name__, "jsonschema", data)
                    self._schemas[kind] = schema
            channel = self._writer.register_channel(key, "json", schema)
            self._channels[key] = channel
        return channel

    def drain(self, timeout: float) -> None:
        """Write and file every sample that came, waiting up to `timeout` for the first."""
        try:
            key, payload = self.samples.get(timeout=timeout)
        except queue.Empty:
            return
        while True:
            self._record(key, payload)
            try:
                key, payload = self.samples.get_nowait()
            except queue.Empty:
                return

    def _record(self, key: str, payload: bytes) -> None:
        kind = wire.topic_type(key)
        robot = key.split("/")[1] if key.count("/") >= 3 else ""
        log = self.logs.get(robot)
        message = None
        if kind in FILED:
            try:
                message = wire.decode(payload, kind)
            except wire.WireError:
                message = None
        t = getattr(message, "t", None)
        if t is None and log is not None:
            t = log.t
        stamp = int(max(float(t or 0.0), 0.0) * 1e9)
        self._sequence += 1
        self._writer.add_message(self._channel(key, kind), stamp, payload, stamp, self._sequence)
        if log is not None and message is not None:
            self._file_message(robot, log, message)

    def _file_message(self, robot: str, log: RobotLog, message: msgspec.Struct) -> None:
        match message:
            case wire.Clock():
                log.t = max(log.t, message.t)
                self._ack(robot, message)
            case wire.Truth():
                log.truths.append(message)
            case wire.Pose():
                log.poses.append(message)
            case wire.SimEvent():
                log.sim_events.append(message)
            case wire.SupervisorEvent():
                log.events.append(message)
                if message.kind == "mission-finished":
                    log.finished = True
            case wire.Alarm():
                log.alarms.append(message)
            case wire.PerceptionEvent():
                log.percepts.append(message)

    def close(self) -> None:
        self._writer.finish()
        self._file.close()


def _node_args(spec: RunSpec, robot: RobotRun, index: int) -> dict[str, list[str]]:
    common = ["--robot", robot.name]
    sim = ["sim", "--places", str(spec.places), "--start", robot.start]
    sim += ["--seed", str(spec.seed + index), *common]
    for node in (*NODES, "recorder"):
        sim += ["--expect", node]
    if spec.realtime is not None:
        sim += ["--realtime", str(spec.realtime)]
    if spec.world is not None:
        sim += ["--world", str(spec.world)]
    if index > 0:
        sim += ["--listen", "tcp/127.0.0.1:0"]
    supervisor = ["supervisor", "--places", str(spec.places), "--start", robot.start]
    supervisor += ["--mission", str(robot.mission_file), *common]
    for rules in spec.rules:
        supervisor += ["--rules", str(rules)]
    return {
        "sim": sim,
        "vehicle": ["vehicle", *common],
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
    """Plan, start the nodes, record until every mission finished or the time is up."""
    plans = plan_robots(spec)
    end = max(
        [plan.duration for plan in plans.values()]
        + [task.window.end for robot in spec.robots for task in robot.mission.tasks]
    )
    deadline = spec.timeout if spec.timeout is not None else end + GRACE
    spec.out.mkdir(parents=True, exist_ok=True)
    names = [robot.name for robot in spec.robots]
    recorder = Recorder(spec.out / "run.mcap", names)
    started = time.monotonic()
    stopped_by = "deadline"
    explained: dict[str, list[str]] = {}
    try:
        with Launch(log_dir=spec.out / "logs") as launch:
            with open_session(peer_options(connect=(launch.hub,))) as session:
                subscriber = session.declare_subscriber(f"{wire.ROOT}/**", recorder.on_sample)
                try:
                    for index, robot in enumerate(spec.robots):
                        for node, args in _node_args(spec, robot, index).items():
                            launch.start(
                                f"{robot.name}-{node}", args, hub=index == 0 and node == "sim"
                            )
                    recorder.join(session, launch.failed)
                    seen = {name: 0 for name in names}
                    while True:
                        recorder.drain(0.05)
                        for name, log in recorder.logs.items():
                            for event in log.events[seen[name] :]:
                                on_event(name, event)
                            seen[name] = len(log.events)
                        t = min(log.t for log in recorder.logs.values())
                        on_progress(t, deadline)
                        if all(log.finished for log in recorder.logs.values()) and t >= end:
                            stopped_by = "finished"
                            break
                        if t >= deadline:
                            break
                        if launch.failed():
                            stopped_by = "a node exited"
                            break
                    if explain:
                        explained = {name: _status(session, name) for name in names}
                finally:
                    subscriber.undeclare()
            exits = launch.stop()
    finally:
        recorder.drain(0.0)
        recorder.close()
    return RunResult(
        spec, plans, recorder.logs, time.monotonic() - started, exits, stopped_by, explained
    )
