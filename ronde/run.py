"""`ronde run`: a mission planned, then flown by separate node processes on loopback zenoh.

The run forks one `sim` node for every robot (each in its own copy of the building, each
with its vehicle controller hosted by the sim) and, for each robot, `perception` and
`supervisor` nodes in that robot's namespace, lockstep members of the sim, on the run's own
zenoh endpoint (the nodes find each other through it). Forked, they start with the
building, missions and plans the run has already read. The sim records the robots' traffic
into `run.mcap` (one JSON channel per key) and stops once every mission has finished or the
time is up; the run process follows the sim's clocks and the supervisors' events meanwhile,
and reads what the sim files for it as it is written: the logs the verdicts and pictures
are made from. The plan a report gives is the one each supervisor announced on `supervisor/plan`;
the run plans only to refuse an infeasible mission before a process starts and to know how
long to wait. What the run flies is described in its `run.json` (ronde.runfile), which the
sim attaches to the recording and the run answers on each robot's `run/description`.

The run holds the nodes' processes, so it carries out the world script's kills and stalls
as the sim announces them on `sim/events` (ronde.sim.node): SIGKILL for a kill, SIGSTOP
for a stall, SIGCONT at a short stall's end, SIGKILL for a node lost; at a "restart" it
spawns the node again (RESTARTS times a node at most), which joins when the sim says.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import json
import math
import os
import queue
import signal
import struct
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import msgspec
import zenoh

from ronde import wire
from ronde.bus import BusOptions, member_options, open_session, peer_options, run_options
from ronde.launch import Launch, free_port
from ronde.missions.taskfile import Mission, check_against
from ronde.places.graph import build_graph
from ronde.places.model import PlaceNetwork
from ronde.runfile import MEDIA_TYPE, NAME, describe

if TYPE_CHECKING:
    import networkx as nx

    from ronde.access import Tls
    from ronde.calibration import Calibration
    from ronde.missions.planner import Plan

JOURNAL = "journal.sqlite"  # the supervisors' journal in the run's folder (docs/runs.md §6)
MEMBERS = ("perception", "supervisor")  # each robot's nodes beside the sim
RESTARTS = 3  # replacements each node of a robot may get in a run
GRACE = 120.0  # sim s allowed beyond the plan's duration before a run is stopped
LAST_EVENTS = 0.01  # s the run listens on once the sim has ended, for its last events
ELLIPSE_EVERY = 5.0  # s of sim time between two estimates kept with their covariance
FRAME_MESSAGES = 1000  # messages filed in one frame
FRAME = struct.Struct("<I")  # the length of a frame, before it
ASK = 0.25  # s between two questions to the sim about its clock (each one costs it a callback)
FILE_TIMES = 1.0  # s: how much earlier than the clock a file's time may be (it is coarser)
FILED = {  # what the run's report is made from
    wire.Truth,
    wire.Pose,
    wire.SimEvent,
    wire.SupervisorEvent,
    wire.Alarm,
    wire.PerceptionEvent,
    wire.MissionPlan,
    wire.PerceptionModel,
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
    foxglove: int | None = None  # the port of a live Foxglove WebSocket on localhost, if any
    walls: bool = True  # perception corrects the pose from the walls (False: beacons alone)
    secure: bool = False  # access control: per-role credentials and rules (ronde.access)
    tls: Tls | None = None  # and mutual TLS with these certificates


class Estimate(msgspec.Struct, frozen=True):
    """A `vehicle/pose` as the report keeps every one of them: where the vehicle put
    itself (its covariance is kept every ELLIPSE_EVERY s)."""

    t: float
    x: float
    y: float
    theta: float


@dataclass
class RobotLog:
    """What the network said about one robot."""

    truths: list[wire.Truth] = field(default_factory=list)
    poses: list[Estimate] = field(default_factory=list)  # every tick's
    ellipses: list[wire.Pose] = field(default_factory=list)  # one every ELLIPSE_EVERY s
    sim_events: list[wire.SimEvent] = field(default_factory=list)
    events: list[wire.SupervisorEvent] = field(default_factory=list)
    alarms: list[wire.Alarm] = field(default_factory=list)
    percepts: list[wire.PerceptionEvent] = field(default_factory=list)
    plan: wire.MissionPlan | None = None  # as the supervisor announced it
    model: wire.PerceptionModel | None = None  # perception's last composite model
    t: float = 0.0
    finished: bool = False


class Interrupted(Exception):
    """A run stopped by SIGINT or SIGTERM: the signal, the sim time it came at, the nodes
    stopped (name: exit code) and the files the run wrote before it."""

    def __init__(self, signum: int, t: float, exits: dict[str, int], left: list[Path]) -> None:
        self.signum, self.t, self.exits, self.left = signum, t, exits, left
        super().__init__(f"{signal.Signals(signum).name} at sim {t:.1f} s")

    def __reduce__(self) -> tuple[type, tuple[int, float, dict[str, int], list[Path]]]:
        return Interrupted, (self.signum, self.t, self.exits, self.left)


@dataclass
class RunResult:
    spec: RunSpec
    logs: dict[str, RobotLog]
    wall: float | None  # None: not measured (a run judged again from its recording)
    exits: dict[str, int]
    stopped_by: str
    explain: dict[str, list[str]] = field(default_factory=dict)
    usage: dict[str, dict[str, float]] = field(default_factory=dict)  # each node's CPU, memory
    clock: dict[str, float] = field(default_factory=dict)  # wall time (epoch s) of events


def plan_robots(spec: RunSpec, graph: nx.DiGraph | None = None) -> dict[str, Plan]:
    """Every robot's plan; Infeasible with every reason of every robot when one fails."""
    from ronde.missions.planner import Infeasible, plan_mission  # where a run is planned

    graph = build_graph(spec.network) if graph is None else graph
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


def _file_message(log: RobotLog, key: str, payload: bytes) -> None:
    """Decode one message into the robot's log (a pose lightly, but every ELLIPSE_EVERY s)."""
    kind = wire.topic_type(key)
    if kind is wire.Pose:
        estimate = wire.decode(payload, Estimate)
        log.poses.append(estimate)
        if not log.ellipses or estimate.t >= log.ellipses[-1].t + ELLIPSE_EVERY:
            log.ellipses.append(wire.decode(payload, wire.Pose))
        return
    match wire.decode(payload, kind) if kind in FILED else None:
        case wire.Truth() as truth:
            log.truths.append(truth)
            log.t = max(log.t, truth.t)
        case wire.SimEvent() as event:
            log.sim_events.append(event)
        case wire.SupervisorEvent() as event:
            log.events.append(event)
            log.finished = log.finished or event.kind == "mission-finished"
        case wire.Alarm() as alarm:
            log.alarms.append(alarm)
        case wire.PerceptionEvent() as percept:
            log.percepts.append(percept)
        case wire.MissionPlan() as plan:
            log.plan = plan
        case wire.PerceptionModel() as model:
            log.model = model


def read_logs(path: Path, robots: list[str]) -> dict[str, RobotLog]:
    """What a recording says about each robot; an unreadable sample is skipped."""
    from ronde.recording import read_recording

    logs = {name: RobotLog() for name in robots}
    if not path.exists():
        return logs
    for key, payload, _ in read_recording(path):
        log = logs.get(key.split("/")[1])
        if log is not None:
            try:
                _file_message(log, key, payload)
            except wire.WireError:
                continue
    return logs


class Filed(msgspec.Struct, frozen=True):
    """A frame of what the sim of a run files for the run as it records: messages the
    report is made from, as (key, payload), and, last, the wall times (epoch s) of the
    sim's first tick and of its end."""

    messages: list[tuple[str, bytes]] = []
    clock: dict[str, float] = {}


class FiledReader:
    """What the sim of a run files for it (ronde.filing.FilingRecording), read as it is
    written: each robot's log and the sim's clock, from the frames it has written whole so
    far; a message that is no message of its key is skipped."""

    def __init__(self, path: Path, robots: list[str]) -> None:
        self.path = path
        self.logs = {name: RobotLog() for name in robots}
        self.clock: dict[str, float] = {}
        self._decoder = msgspec.msgpack.Decoder(Filed)
        self._offset = 0  # where the first frame not read yet starts

    def read(self) -> None:
        """File the frames written whole since the last read (none before the sim starts;
        a frame cut short, the sim stopped while filing it, is never read)."""
        try:
            stream = self.path.open("rb")
        except OSError:
            return
        with stream:
            stream.seek(self._offset)
            while len(head := stream.read(FRAME.size)) == FRAME.size:
                size = FRAME.unpack(head)[0]
                data = stream.read(size)
                if len(data) < size:
                    return  # still being written
                try:
                    frame = self._decoder.decode(data)
                except msgspec.DecodeError:
                    return
                self._offset = stream.tell()
                self._file(frame)

    def _file(self, frame: Filed) -> None:
        self.clock |= frame.clock
        for key, payload in frame.messages:
            log = self.logs.get(key.split("/")[1])
            if log is not None:
                try:
                    _file_message(log, key, payload)
                except wire.WireError:
                    continue


class Progress:
    """The sims' clocks (asked for, not subscribed to: a subscriber would cost every tick a
    delivery) and, as they come, the messages on the robots' `told` topics (the supervisors'
    events always: they say when a mission has finished), each also a byte on the pipe
    `woken`, for the run to wait on."""

    def __init__(
        self, session: zenoh.Session, robots: list[str], told: tuple[str, ...] = ()
    ) -> None:
        self.session = session
        self.t = {name: 0.0 for name in robots}
        self.finished: set[str] = set()
        self.events: queue.SimpleQueue[tuple[str, bytes]] = queue.SimpleQueue()
        self.woken, self._wake = os.pipe()  # a byte for each message: the run waits on it
        os.set_blocking(self.woken, False)
        os.set_blocking(self._wake, False)
        self._status = wire.encode(wire.LockstepRequest(op="status", node="run"))
        self._subscribers = [
            session.declare_subscriber(f"{wire.ROOT}/*/{topic}", self._on_message)
            for topic in dict.fromkeys(("supervisor/events", *told))
        ]

    def _on_message(self, sample: zenoh.Sample) -> None:
        self.events.put((str(sample.key_expr), sample.payload.to_bytes()))
        with contextlib.suppress(BlockingIOError):  # full: the run has yet to look, and will
            os.write(self._wake, b"m")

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

    def news(self) -> list[tuple[str, bytes]]:
        """The messages (key, payload) that came from the robots (a readable `woken` says
        some did)."""
        with contextlib.suppress(BlockingIOError):
            while os.read(self.woken, 4096):
                pass
        found = []
        while not self.events.empty():
            key, payload = self.events.get()
            robot = key.split("/")[1]
            if robot in self.t:
                found.append((key, payload))
                if key.endswith("/supervisor/events"):
                    event = wire.decode(payload, wire.SupervisorEvent)
                    self.t[robot] = max(self.t[robot], event.t)
                    if event.kind == "mission-finished":
                        self.finished.add(robot)
        return found

    def close(self) -> None:
        for subscriber in self._subscribers:
            subscriber.undeclare()
        os.close(self.woken)
        os.close(self._wake)


def filed_path(spec: RunSpec) -> Path:
    """Where the sim of a run of `spec` files what the report is made from
    (ronde.filing.FilingRecording)."""
    return (spec.out / "logs" / "filed.msgpack").resolve()


def hosted_robots(spec: RunSpec) -> list[tuple[str, str, Calibration | None]]:
    """Each robot as the sim hosts it: its name, its start place and its vehicle's
    calibration, read from its file."""
    from ronde.calibration import load_calibration

    return [
        (r.name, r.start, load_calibration(r.calibration) if r.calibration else None)
        for r in spec.robots
    ]


def _peers(session: zenoh.Session, opened: float, query: zenoh.Query) -> None:
    """Answer the sim, waiting to start until the sessions linked to the hub (watchers,
    recorders) are linked to it too: their ids, and how long the hub has been open."""
    zids = [str(zid) for zid in session.info.peers_zid()]
    answer = {"peers": zids, "open": time.monotonic() - opened}
    query.reply(query.key_expr, json.dumps(answer).encode())


def _fork_nodes(
    launch: Launch,
    spec: RunSpec,
    graph: nx.DiGraph,
    plans: dict[str, Plan],
    description: bytes,
    record: Path,
    filed: Path,
    nodes: dict[str, Callable[[], None]],
) -> dict[str, Path]:
    """Fork the sim (which records into `record`, carrying the run's `description`, and
    files what the report is made from into `filed`), then each robot's perception and
    supervisor, whose work goes into `nodes` by process name. The sim imports its own
    modules and reads its world script once forked (it is the only process that needs
    them; the script was checked before the run began), while this one imports
    the members' modules, once for all of them, before it forks them. A secure run's roles'
    configuration files (ronde.secure), written first; none otherwise."""
    from ronde.supervisor.journal import remove as remove_journal

    run, sim_endpoint = (launch.hub,), (f"tcp/127.0.0.1:{free_port()}",)
    roles = {}
    if spec.secure:
        from ronde.secure import write_secure

        roles = write_secure(spec.out / "secure", launch.hub, sim_endpoint[0], spec.tls)
    members = (*sim_endpoint, *run)
    network = spec.network
    robots = hosted_robots(spec)

    def sim() -> None:
        from ronde.filing import FilingRecording
        from ronde.foxglove.scene import Scene
        from ronde.sim.core import SimConfig
        from ronde.sim.node import serve as simulate
        from ronde.sim.node import simulated
        from ronde.sim.script import load_world

        world = load_world(spec.world, network) if spec.world is not None else None
        sims = simulated(network, robots, spec.seed, world, True, set(MEMBERS), SimConfig())
        options = run_options(sim_endpoint, run, roles.get("sim"))
        scene = functools.partial(Scene, network)  # Foxglove's messages beside ronde's
        with FilingRecording(record, filed, scene) as recording:
            recording.attach(NAME, description, MEDIA_TYPE)
            clock = simulate(
                sims, options, spec.realtime, spec.timeout, recording, wire.RUN_PEERS, RESTARTS
            )
            recording.file(Filed(clock=clock))

    journal = spec.out / JOURNAL
    remove_journal(journal)  # a run starts its missions anew; a supervisor started again resumes

    launch.fork("sim", sim)
    from ronde.perception.node import serve as perceive  # noqa: F401 (loaded once, before the forks)
    from ronde.supervisor.node import serve as supervise  # noqa: F401 (loaded once, before the forks)

    if spec.foxglove is not None:  # it listens, as a watcher does: the members link to it
        viewer = peer_options(connect=(*sim_endpoint, *run), eager=True)
        if spec.secure:  # the viewer's credentials: linked to the hub alone
            viewer = peer_options(connect=run, config_file=roles["foxglove"], eager=True)
        launch.fork("foxglove", functools.partial(_show, spec, viewer, time.time_ns()))
    for robot in spec.robots:
        perceiving = functools.partial(_perception, spec, robot, members, roles.get("perception"))
        supervising = functools.partial(
            _supervisor,
            spec,
            graph,
            plans[robot.name],
            robot,
            members,
            roles.get("supervisor"),
            journal,
        )
        nodes[f"{robot.name}-perception"] = perceiving
        nodes[f"{robot.name}-supervisor"] = supervising
    for name, node in nodes.items():
        launch.fork(name, node)
    return roles


def _perception(
    spec: RunSpec, robot: RobotRun, members: tuple[str, ...], role: Path | None
) -> None:
    """A robot's perception node in a run."""
    from ronde.perception.node import serve
    from ronde.perception.perceiver import Settings

    member = member_options(members, role)
    serve(spec.network, robot.name, member, Settings(walls=spec.walls), leave_with_clock=False)


def _supervisor(
    spec: RunSpec,
    graph: nx.DiGraph,
    plan: Plan,
    robot: RobotRun,
    members: tuple[str, ...],
    role: Path | None,
    journal: Path,
) -> None:
    """A robot's supervisor node in a run: from the mission's start, or resuming from the
    run's journal when it is started again."""
    from ronde.supervisor.core import SupervisorCore
    from ronde.supervisor.node import serve

    core = SupervisorCore(spec.network, graph, robot.mission, plan, spec.rules)
    place = spec.network.places[robot.start]
    pose = (place.x, place.y, math.radians(place.heading or 0.0))
    member = member_options(members, role)
    serve(core, pose, robot.name, member, leave_with_clock=False, journal=journal)


class Faults:
    """The world script's kills and stalls carried out on the run's processes, as the
    sim's events announce them; the nodes' work, to spawn their replacements."""

    def __init__(self, launch: Launch, nodes: dict[str, Callable[[], None]]) -> None:
        self.launch = launch
        self.nodes = nodes

    def heard(self, key: str, payload: bytes) -> None:
        """Carry out what a sim event asks of the processes (nothing for most; nothing for
        a payload that is no SimEvent)."""
        try:
            event = wire.decode(payload, wire.SimEvent)
        except wire.WireError:
            return
        name = f"{key.split('/')[1]}-{event.detail.get('node')}"
        if name not in self.nodes:
            return
        fault, state = event.detail.get("fault"), event.detail.get("state")
        if (event.kind == "fault" and fault == "kill") or event.kind == "node-lost":
            self.launch.retire(name)
        elif event.kind == "fault" and fault == "stall":
            self.launch.send(name, signal.SIGCONT if state == "end" else signal.SIGSTOP)
        elif event.kind == "restart":
            self.launch.retire(name)  # a lost node still alive
            count = event.detail.get("count")
            self.launch.spawn(name, self.nodes[name], log=f"{name}.restart-{count}")


def _show(spec: RunSpec, options: BusOptions, start_ns: int) -> None:
    """The run's live Foxglove WebSocket (ronde.foxglove.node), a node of its own."""
    from ronde.foxglove.node import serve

    assert spec.foxglove is not None
    serve(spec.network, [robot.name for robot in spec.robots], spec.foxglove, options, start_ns)


def _status(session: zenoh.Session, robot: str) -> list[str]:
    """The supervisor's explanation of the goals it did not dispatch."""
    for reply in session.get(wire.Keys(robot).mission, payload=b"status", timeout=2.0):
        if reply.ok is not None:
            return list(json.loads(reply.ok.payload.to_bytes()).get("explain", []))
    return ["no answer from the supervisor"]


def run(
    spec: RunSpec,
    on_event: Callable[[str, bytes], None] = lambda key, payload: None,
    on_progress: Callable[[float, float], None] = lambda t, end: None,
    explain: bool = False,
    told: tuple[str, ...] = (),
    on_planned: Callable[[], None] = lambda: None,
    on_ended: Callable[[], None] = lambda: None,
) -> RunResult:
    """Plan (to refuse an infeasible mission before a process starts, and to know how long
    to wait), call `on_planned` (which may fork a process of its own: the nodes' modules
    are not imported yet), fork the nodes, follow them until every mission finished or the
    time is up, telling `on_event` the supervisors' events and the messages on the robots'
    `told` topics (node/topic) as they come, and `on_ended` once the sim has ended (what it
    filed is complete); then read what the sim filed into the robots' logs, the plan each
    supervisor announced among them. A SIGINT or SIGTERM stops the nodes and raises
    Interrupted, saying what the run left."""
    graph = build_graph(spec.network)
    plans = plan_robots(spec, graph)
    end = max(
        [plan.duration for plan in plans.values()]
        + [task.window.end for robot in spec.robots for task in robot.mission.tasks]
    )
    deadline = spec.timeout if spec.timeout is not None else end + GRACE
    spec = dataclasses.replace(spec, timeout=deadline)
    spec.out.mkdir(parents=True, exist_ok=True)
    names = [robot.name for robot in spec.robots]
    record = (spec.out / "run.mcap").resolve()
    filed = filed_path(spec)
    for stale in (record, filed):
        stale.unlink(missing_ok=True)
    filing = FiledReader(filed, names)
    description = wire.encode(describe(spec))
    (spec.out / NAME).write_bytes(description)
    started, written = time.monotonic(), time.time() - FILE_TIMES
    clock = {"run": time.time()}  # and the sim's first_tick and ended
    explained: dict[str, list[str]] = {}
    terminated = threading.Event()  # a SIGINT or SIGTERM to the run: stop the nodes too
    caught: list[int] = []

    def on_signal(signum: int, frame: object) -> None:
        caught.append(signum)
        terminated.set()

    on_planned()
    previous = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    t, sim_ended = 0.0, False
    try:
        with Launch(spec.listen, log_dir=spec.out / "logs") as launch:
            nodes: dict[str, Callable[[], None]] = {}
            roles = _fork_nodes(launch, spec, graph, plans, description, record, filed, nodes)
            hub = run_options((launch.hub,), (), roles.get("run"))
            with open_session(hub) as session:
                for name in names:  # for a recorder that joins
                    session.declare_queryable(
                        wire.Keys(name).run, lambda query: query.reply(query.key_expr, description)
                    )
                opened = time.monotonic()
                session.declare_queryable(
                    wire.RUN_PEERS, functools.partial(_peers, session, opened)
                )
                progress = Progress(session, names, ("sim/events", *told))
                faults = Faults(launch, nodes)

                def heard(key: str, payload: bytes) -> None:
                    if key.endswith("/sim/events"):
                        faults.heard(key, payload)
                        if "sim/events" not in told:
                            return
                    on_event(key, payload)

                try:
                    stopped_by = _follow(
                        launch, progress, filing, deadline, terminated, heard, on_progress
                    )
                    sim_ended = "sim" in launch.failed()  # else a member stopped the run
                    if sim_ended and not terminated.is_set():
                        on_ended()
                    if explain and not terminated.is_set():
                        explained = {name: _status(session, name) for name in names}
                finally:
                    progress.close()
                    t = min(progress.t.values())
            launch.terminate()  # the members end while the last logs are read
            filing.read()
            logs = filing.logs
            clock |= filing.clock
            exits = launch.stop()
            if not sim_ended and not terminated.is_set():
                on_ended()
            usage = launch.usage()
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    if caught:
        left = [path for path in sorted(spec.out.rglob("*")) if _written_since(path, written)]
        raise Interrupted(caught[0], t, exits, left)
    wall = time.monotonic() - started
    return RunResult(spec, logs, wall, exits, stopped_by, explained, usage, clock)


def _follow(
    launch: Launch,
    progress: Progress,
    filing: FiledReader,
    deadline: float,
    terminated: threading.Event,
    on_event: Callable[[str, bytes], None],
    on_progress: Callable[[float, float], None],
) -> str:
    """Tell the events as they come and the sim time every ASK s, reading what the sim
    filed meanwhile, until the sim stops (every mission has finished, or the time is up),
    a node exits or the run is terminated; which of those stopped it. In between it
    sleeps until a message comes or a node exits."""
    asked = 0.0
    while not terminated.is_set():
        for key, payload in progress.news():
            on_event(key, payload)
        if time.monotonic() >= asked + ASK:
            asked = time.monotonic()
            progress.ask()
            on_progress(min(progress.t.values()), deadline)
            filing.read()
        failed = launch.failed()
        if failed:
            time.sleep(LAST_EVENTS)
            for key, payload in progress.news():  # the last, sent as the sim ended
                on_event(key, payload)
            if failed.get("sim") != 0:
                return "a node exited"
            return "finished" if progress.finished >= set(progress.t) else "deadline"
        launch.wait_any(max(asked + ASK - time.monotonic(), 0.0), also=(progress.woken,))
    return "terminated"


def _written_since(path: Path, since: float) -> bool:
    """Whether `path` is a file written to at or after the wall time `since`."""
    return path.is_file() and path.stat().st_mtime >= since
