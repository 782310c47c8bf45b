"""The `sim` node: simulated robots, each in its own world, and each robot's vehicle
controller, on the bus.

One sim process runs every robot of a run. Each robot's world (SimCore) advances one
80 ms tick at a time. In lockstep the sim hosts each robot's vehicle controller (docs/design.md
§1.1, ronde.vehicle.hosted) and calls it once per tick with that tick's encoder counts; its
wheel orders drive the world from the next tick. Its zenoh face is the stand-alone
vehicle's: the `vehicle/cmd` queryable with the same text protocol and replies (an outside
client's command is applied at once, between two cycles), its estimate on `vehicle/pose`.

The other nodes are lockstep members (ronde.sim.lockstep): each joins on the robot's
`sim/lockstep` queryable (answered on the sim's loop: a join repeated by the session that
holds the name changes nothing, one from another session replaces the member, and the
reply names the first tick whose batch is the new member's), gets one Batch on
`sim/batch/<node>` on each of its ticks and answers it with one Ack, which carries the
vehicle commands it computed on that tick. Every robot's world runs its physics of tick j
while the members work; each vehicle's cycle of tick j waits only for the
acknowledgements whose commands take effect by then. Before the first tick every
expected member must have joined (its batch subscription seen by the sim: a zenoh
matching listener) and acknowledged its batch of tick 0, whose commands take effect before
the first cycle; in a run, the sessions linked to the run's hub (a watcher or a recorder
started first) must be linked to the sim too, for up to a second. A member silent for
`lost_after` wall seconds is dropped, so a crashed node cannot stall the world. Once every
member that ends the run (the supervisors) has said it is done, the sim stops. With
`realtime` set, ticks are paced on the wall clock at that factor instead, and nobody is
waited for. Every robot's `sim/control` queryable pauses and resumes the one clock of all
of them and sets its speed (ronde.pace): in lockstep, a speed caps the pace at that many
times real time, the members still waited for; in realtime, it is the factor.

With `vehicle` "external" the controller is a stand-alone `ronde vehicle` speaking encoders
and motors over zenoh, and the sim works as before hosting existed: it computes tick k + 1
while the vehicle works on tick k, so wheel orders given on tick k drive the wheels from
tick k + 2; the members' batches of tick k go out once the vehicle's estimate of tick k is
in, and their commands are sent to the vehicle's queryable before tick k + 1 is published.

A kill or a stall of the world script (sim.script) is carried out on the lockstep at the
cycle of the tick it falls in, once the node has answered the batches it was sent: the
node is dropped (it gets no batch, and nothing it says counts) and whoever holds the
processes is told by the tick's "fault" event. A stall shorter than NOTICE sim seconds
ends with the node taken back as it was; a longer one is a "node-lost" at NOTICE. With
`restarts`, a killed or lost node is given a replacement at most that many times: a
"restart" event says when it joins, RESTART sim seconds after the node went, and the sim
waits for it at that tick (up to REJOIN_WAIT wall seconds), so a run with faults stays
one run.

The sonar ring and the beacon sensor report on `sim/sonar` and `sim/beacons` every
`report_every`-th tick; the clock, encoders, truth, pose and wheel orders go out every
tick; each only while something subscribes to it. The recording gets every message in
process, whoever listens: what the sim sends, each acknowledgement (and the events it
reports) at the cycle it takes effect, and whatever else it hears on the robots' keys.
"""

from __future__ import annotations

import math
import sys
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import msgspec

from ronde import wire
from ronde.bus import EAGER_RETRY, BusOptions
from ronde.calibration import Calibration
from ronde.node import Node
from ronde.pace import Pace
from ronde.places.model import PlaceNetwork
from ronde.recording import Recording
from ronde.robot import RobotConfig
from ronde.sim.core import SimConfig, SimCore, TickOutput, start_pose
from ronde.sim.lockstep import Lockstep, Member
from ronde.sim.script import WorldScript
from ronde.vehicle.core import VehicleCore
from ronde.vehicle.hosted import HostedVehicle

REPORTED = (
    "perception/events",
    "perception/model",
    "supervisor/events",
    "supervisor/alarms",
    "supervisor/plan",
)
MAX_EVERY = 1000  # ticks
LINK_WAIT = 1.0  # s the first tick may wait for the watchers of a run to link to the sim
HUB_SETTLE = 3 * EAGER_RETRY  # s a run's hub is open before those waiting for it are in
RESTART = 3.0  # sim s from a node's going to its replacement's joining
NOTICE = 1.0  # sim s a stalled node stays silent before it is lost
REJOIN_WAIT = 60.0  # wall s the sim waits at a tick for a replacement to join


class HubPeers(msgspec.Struct):
    """What a run's hub says of the sessions linked to it (wire.RUN_PEERS)."""

    peers: list[str]  # their ids
    open: float  # s since it opened


@dataclass
class Joining:
    """A member's join: the request, and the first tick whose batch is its own (those of
    earlier ticks went to whoever held its name before)."""

    request: wire.LockstepRequest
    first: int


@dataclass
class Down:
    """A member out of the lockstep by a fault: as it was, and the ticks it may come back
    (a short stall's end), be found lost (a long one) or be replaced."""

    member: Member
    resume: int | None = None
    lost: int | None = None
    back: int | None = None


@dataclass
class RobotSim:
    """One robot: its world, its vehicle controller (None when stand-alone) and its lockstep."""

    keys: wire.Keys
    core: SimCore
    vehicle: HostedVehicle | None
    expect: set[str]
    lockstep: Lockstep = field(default_factory=Lockstep)
    lock: threading.Lock = field(default_factory=threading.Lock)  # the vehicle's state
    shown: wire.Clock | None = None  # the last tick done
    out: TickOutput | None = None  # what that tick produced
    joining: dict[str, Joining] = field(default_factory=dict)  # until their subscriptions
    # reach the sim
    holders: dict[str, Joining] = field(default_factory=dict)  # the join holding each name
    batched: int = -1  # the last tick whose batches went out
    via_motors: set[str] = field(default_factory=set)  # stand-alone vehicles
    motors_tick: int = -1  # the last tick a stand-alone vehicle answered with wheel orders
    pose: wire.Pose | None = None  # a stand-alone vehicle's latest estimate
    ranges: list[wire.SonarRange] = field(default_factory=list)  # since the last sonar report
    collected: dict[str, tuple[list[wire.SonarRange], list[wire.SimEvent]]] = field(
        default_factory=dict
    )  # what each member gets in its next batch
    replies: dict[str, list[wire.Reply]] = field(default_factory=dict)  # stand-alone vehicle's
    acks: list[tuple[int, int, str, bytes, wire.Ack]] = field(default_factory=list)
    waiting_since: float = 0.0
    down: dict[str, Down] = field(default_factory=dict)  # members out by a fault
    restarted: dict[str, int] = field(default_factory=dict)  # replacements given, by node

    def gathered(self) -> bool:
        """Every expected member has joined (and a stand-alone vehicle has answered)."""
        present = self.lockstep.members.keys() | self.via_motors
        return self.expect <= present and not self.joining


class SimNode:
    """Runs the SimCores of one or more robots on the bus."""

    def __init__(
        self,
        node: Node,
        robots: list[RobotSim],
        realtime: float | None = None,
        duration: float | None = None,
        lost_after: float = 5.0,
        recording: Recording | None = None,
        hub: str | None = None,
        restarts: int = 0,
    ) -> None:
        self.node = node
        self.restarts = restarts  # replacements each node of a robot may get
        self.hub = hub  # the key of a queryable naming the sessions linked to a run's hub
        self.robots = robots
        self.recording = recording
        self.realtime = realtime
        self.duration = duration
        self.lost_after = lost_after
        self.started = False
        self.clock: dict[str, float] = {}  # wall times (epoch s): first_tick, ended
        self.tick = 0  # the last tick every robot has done
        self.now = 0.0  # the sim time of the tick being done, for the recording
        self.pace = Pace("realtime", realtime) if realtime is not None else Pace("lockstep")
        self._pace_lock = threading.Lock()  # the pace is changed from zenoh's threads
        for robot in robots:
            node.queryable(robot.keys.control, self._on_control)
            node.tap(robot.keys.all, lambda key, payload, r=robot: self._on_heard(r, key, payload))
            node.queryable(
                robot.keys.lockstep, lambda p, r=robot: self._on_lockstep(r, p), on_loop=True
            )
            if robot.vehicle is not None:
                node.queryable(robot.keys.cmd, lambda p, r=robot: self._on_command(r, p))

    # What the sim hears

    def _on_heard(self, robot: RobotSim, key: str, payload: bytes) -> None:
        """Dispatch what another session put on the robot's keys; record what no
        acknowledgement will bring."""
        topic = key.split("/", 2)[2]
        if topic.startswith("sim/ack/"):
            self._on_ack(robot, payload)
            return
        if topic == "vehicle/motors" and robot.via_motors:
            self._record(key, payload, checked=False)
            self._on_motors(robot, payload)
            return
        if topic == "vehicle/pose" and robot.via_motors:
            self._record(key, payload, checked=False)
            robot.pose = wire.decode(payload, wire.Pose)
            return
        if topic not in REPORTED:
            self._record(key, payload, checked=False)
        if topic == "sim/doors":
            command = wire.decode(payload, wire.DoorCommand)
            robot.core.set_door(command.door, command.open)

    def _on_motors(self, robot: RobotSim, payload: bytes) -> None:
        order = wire.decode(payload, wire.Motors)
        if not (math.isfinite(order.left) and math.isfinite(order.right)):
            raise wire.WireError("Motors: left and right must be finite numbers")
        robot.core.set_motors(order.left, order.right)
        if robot.shown is not None and order.t >= robot.shown.t - 1e-9:
            robot.motors_tick = robot.shown.tick

    def _on_ack(self, robot: RobotSim, payload: bytes) -> None:
        """A member's acknowledgement: its commands scheduled for its lag (for the first
        cycle, on tick 0), recorded at the cycle they take effect."""
        ack = wire.decode(payload, wire.Ack)
        member = robot.lockstep.acked(ack)
        lag = 1 if ack.tick == 0 or robot.vehicle is None else member.lag
        if robot.vehicle is not None:
            with robot.lock:
                robot.vehicle.schedule(member.name, ack.tick, lag, ack.commands)
        robot.acks.append((ack.tick + lag, ack.tick, member.name, payload, ack))

    def _on_lockstep(self, robot: RobotSim, payload: bytes) -> bytes:
        """Join, leave or status, carried out and answered on the node's loop, between two
        steps of the lockstep."""
        try:
            request = wire.decode(payload, wire.LockstepRequest)
            _check(request)
        except wire.WireError as exc:
            return wire.encode(wire.Reply(ok=False, error=str(exc)))
        shown = robot.shown
        tick, t = (shown.tick, shown.t) if shown is not None else (0, 0.0)
        if request.op == "join" and request.via == "motors" and robot.vehicle is not None:
            error = (
                f"this sim hosts {robot.keys.robot}'s vehicle controller; start it with "
                "--vehicle external for a stand-alone one"
            )
            return wire.encode(wire.Reply(ok=False, error=error))
        if request.op == "status":
            return wire.encode(wire.Reply(ok=True, command="status", tick=tick, t=t))
        first = self._apply_lockstep(robot, request)
        return wire.encode(wire.Reply(ok=True, command=request.op, tick=tick, first=first))

    def _apply_lockstep(self, robot: RobotSim, request: wire.LockstepRequest) -> int | None:
        """Carry out a join or a leave; for a join, the first tick whose batch is the
        member's. A join repeated by the session holding the name (its reply was lost)
        changes nothing, a leave from a session not holding it neither."""
        name, session = request.node, request.session
        holder = robot.holders.get(name)
        held = holder is not None and session != "" and holder.request.session == session
        if request.op == "join" and held and self._in(robot, name):
            return holder.first
        if request.op == "leave" and session != "" and holder is not None and not held:
            return None
        robot.lockstep.leave(name)
        robot.joining.pop(name, None)
        robot.holders.pop(name, None)
        robot.via_motors.discard(name)
        robot.collected.pop(name, None)
        if request.op == "leave":
            return None
        joining = robot.holders[name] = Joining(request, robot.batched + 1)
        if request.via == "motors":
            robot.via_motors.add(name)
        else:
            self.node.publisher(robot.keys.batch(name))
            robot.joining[name] = joining
        return joining.first

    @staticmethod
    def _in(robot: RobotSim, name: str) -> bool:
        """Whether `name` is joining, a member, or a stand-alone vehicle of the robot."""
        return name in robot.joining or name in robot.lockstep.members or name in robot.via_motors

    def _admit(self, robot: RobotSim) -> None:
        """Members whose batch subscription the sim now sees take part from the next tick
        (from tick 0 before the first)."""
        for name, joining in list(robot.joining.items()):
            down = robot.down.get(name)
            if down is not None and down.back is not None and down.back > self.tick + 1:
                continue  # a replacement joins at its tick
            if not self.node.heard(robot.keys.batch(name)):
                continue
            robot.down.pop(name, None)
            del robot.joining[name]
            request = joining.request
            start = max(joining.first, self.tick + 1 if self.started else 0)
            wants = frozenset(request.wants)
            member = Member(name, request.every, request.lag, wants, request.ends, start)
            robot.lockstep.join(member)
            robot.collected[name] = ([], [])

    def _on_control(self, payload: bytes) -> bytes:
        """Pause, resume or set the speed of every robot's clock (wire.SimControl)."""
        with self._pace_lock:
            return self.pace.ask(payload, self.tick * self._dt(), time.monotonic())

    def _on_command(self, robot: RobotSim, payload: bytes) -> bytes:
        """An outside client's vehicle command, answered from the zenoh thread."""
        assert robot.vehicle is not None
        with robot.lock:
            return wire.encode(robot.vehicle.command(payload))

    # What the sim says

    def _record(self, key: str, payload: bytes, checked: bool = True) -> None:
        """Record a payload at the sim time of the tick being done."""
        if self.recording is not None:
            self.recording.add(key, payload, self.now, checked=checked)

    def _offer(self, key: str, message: wire.Message) -> None:
        self._record(key, self.node.offer(key, message))

    def _publish(self, robot: RobotSim, out: TickOutput, pose: wire.Pose | None) -> None:
        """The tick's messages, encoders first, the clock last (a tick's reports and events
        come before its clock)."""
        keys, offer = robot.keys, self._offer
        robot.shown, robot.out = out.clock, out
        if robot.vehicle is None:
            self._record(keys.encoders, self.node.put(keys.encoders, out.encoders))
        else:
            offer(keys.encoders, out.encoders)
        offer(keys.truth, out.truth)
        if pose is not None:
            offer(keys.pose, pose)
        robot.ranges += out.sonar.ranges
        if out.clock.tick > 0 and out.clock.tick % robot.core.robot.report_every == 0:
            offer(keys.sonar, wire.SonarBatch(t=out.clock.t, ranges=robot.ranges))
            robot.ranges = []
            offer(keys.beacons, out.beacons or wire.BeaconBatch(t=out.clock.t, sightings=[]))
        for event in out.events:
            offer(keys.sim_events, event)
        offer(keys.clock, out.clock)

    def _record_acks(self, robot: RobotSim, tick: int) -> None:
        """The acknowledgements taking effect by this tick's cycle, in a fixed order, and
        the events they report on their own keys."""
        due = sorted((a for a in robot.acks if a[0] <= tick), key=lambda a: a[:3])
        if not due:
            return
        robot.acks = [a for a in robot.acks if a[0] > tick]
        keys = robot.keys
        for _, _, name, payload, ack in due:
            self._record(keys.ack(name), payload)
            for percept in ack.percepts:
                self._record(keys.perception_events, wire.encode(percept))
            for event in ack.events:
                self._record(keys.supervisor_events, wire.encode(event))
            for alarm in ack.alarms:
                self._record(keys.alarms, wire.encode(alarm))
            if ack.plan is not None:
                self._record(keys.plan, wire.encode(ack.plan))
            if ack.model is not None:
                self._record(keys.model, wire.encode(ack.model))

    def _record_ending(self, robot: RobotSim) -> None:
        """The acknowledgements of the members that end the run, left waiting for a cycle
        the ended clock will not run: their last one (the mission's end) is recorded too.
        Other members' are not, whether or not they came in time, so runs stay the same."""
        ending = {name for name, member in robot.lockstep.members.items() if member.ends}
        robot.acks = [a for a in robot.acks if a[2] in ending]
        self._record_acks(robot, sys.maxsize)

    def _batches(self, robot: RobotSim, out: TickOutput, pose: wire.Pose | None) -> None:
        """The tick's batch to every member due, with the parts it wants, recorded."""
        for key, payload in self._send_batches(robot, out, pose):
            self._record(key, payload)

    def _send_batches(
        self, robot: RobotSim, out: TickOutput, pose: wire.Pose | None
    ) -> list[tuple[str, bytes]]:
        """The tick's batch to every member due, with the parts it wants; each key and
        payload sent, for the recording."""
        tick = out.clock.tick
        sent = []
        for sonar, events in robot.collected.values():
            sonar += out.sonar.ranges
            events += out.events
        for member in robot.lockstep.due(tick):
            batch = wire.Batch(tick=tick, t=out.clock.t, dt=out.clock.dt)
            self._fill(robot, member, batch, out, pose)
            key = robot.keys.batch(member.name)
            sent.append((key, self.node.put(key, batch)))
            robot.lockstep.sent(member, tick)
        robot.batched = tick
        return sent

    def _fill(
        self,
        robot: RobotSim,
        member: Member,
        batch: wire.Batch,
        out: TickOutput,
        pose: wire.Pose | None,
    ) -> None:
        """Put into a member's batch the parts it wants, and the replies it is owed."""
        wants, tick = member.wants, batch.tick
        sonar, events = robot.collected[member.name]
        if "sonar" in wants:
            batch.sonar, sonar = sonar, []
        if "events" in wants:
            batch.events, events = events, []
        robot.collected[member.name] = (sonar, events)
        if "beacons" in wants:
            batch.beacons = out.beacons or wire.BeaconBatch(t=out.clock.t, sightings=[])
        if "truth" in wants:
            batch.truth = out.truth
        if "percepts" in wants:
            batch.percepts = robot.lockstep.percepts_for(member, tick)
        if robot.vehicle is None:
            batch.replies = robot.replies.pop(member.name, [])
            batch.poses = [pose] if pose is not None and wants & {"pose", "poses"} else []
            return
        with robot.lock:
            batch.replies = robot.vehicle.take_replies(member.name)
            if "poses" in wants:
                first = tick if member.last is None else member.last + 1
                kept = (robot.vehicle.pose(k) for k in range(first, tick + 1))
                batch.poses = [p for p in kept if p is not None]
            elif "pose" in wants and pose is not None:
                batch.poses = [pose]

    # The hosted vehicle's cycle

    def _cycle(self, robot: RobotSim, out: TickOutput) -> None:
        """Commands due, the vehicle's cycle on the tick's encoders, the tick's batches,
        then its messages. The batches go out first, so that the members work while the sim
        publishes and records the rest; the recording has them last (docs/design.md §1.1)."""
        tick = out.clock.tick
        assert robot.vehicle is not None
        if robot.down or any(e.kind == "fault" for e in out.events):
            self._faults(robot, out)
        self._record_acks(robot, tick)
        with robot.lock:
            motors, pose = robot.vehicle.step(tick, out.encoders)
            said = robot.vehicle.take_events()
        robot.core.set_motors(motors.left, motors.right)
        sent = self._send_batches(robot, out, pose)
        self._publish(robot, out, pose)
        self._offer(robot.keys.motors, motors)
        for event in said:
            self._offer(robot.keys.vehicle_events, event)
        for key, payload in sent:
            self._record(key, payload)

    # Faults

    def _faults(self, robot: RobotSim, out: TickOutput) -> None:
        """Carry out on the lockstep the tick's kills and stalls, and the ends of stalls;
        the events saying so join the tick's."""
        tick, t = out.clock.tick, out.clock.t
        told: list[wire.SimEvent] = []
        for name, down in list(robot.down.items()):
            if down.resume == tick:
                del robot.down[name]
                member = down.member
                again = Member(member.name, member.every, member.lag, member.wants, member.ends)
                again.start = tick
                robot.lockstep.join(again)
                robot.collected[name] = ([], [])
                detail = {"fault": "stall", "state": "end", "node": name}
                told.append(wire.SimEvent(t=t, kind="fault", detail=detail))
            elif down.lost == tick:
                cause = f"no answer for {NOTICE:g} s"
                told.append(
                    wire.SimEvent(t=t, kind="node-lost", detail={"node": name, "cause": cause})
                )
                told += self._replace(robot, name, down, tick, t, "stalled")
        for event in out.events:
            if event.kind != "fault" or event.detail.get("fault") not in ("kill", "stall"):
                continue
            name = str(event.detail["node"])
            member = robot.lockstep.members.get(name)
            if member is None or not self._settle(robot, member):
                continue  # not in the lockstep (gone already, or never joined)
            robot.lockstep.leave(name)
            robot.collected.pop(name, None)
            down = robot.down[name] = Down(member)
            if event.detail["fault"] == "kill":
                told += self._replace(robot, name, down, tick, t, "killed")
            elif float(event.detail["for"]) < NOTICE:
                down.resume = tick + self._ticks(float(event.detail["for"]))
            else:
                down.lost = tick + self._ticks(NOTICE)
        out.events += told

    def _replace(
        self, robot: RobotSim, name: str, down: Down, tick: int, t: float, cause: str
    ) -> list[wire.SimEvent]:
        """A replacement for a node gone, while the robot's restarts last: its tick, and
        the "restart" event saying when it joins."""
        count = robot.restarted.get(name, 0)
        if count >= self.restarts:
            return []
        robot.restarted[name] = count + 1
        down.back = tick + self._ticks(RESTART)
        detail = {"node": name, "cause": cause, "joins": t + RESTART, "count": count + 1}
        return [wire.SimEvent(t=t, kind="restart", detail=detail)]

    def _ticks(self, seconds: float) -> int:
        """The whole ticks in `seconds` of sim time, at least one."""
        return max(1, round(seconds / self._dt()))

    def _settle(self, robot: RobotSim, member: Member) -> bool:
        """Wait for a member's answers to the batches it was sent; False if it is lost
        or the sim stops meanwhile."""
        since = time.monotonic()
        while member.pending and robot.lockstep.members.get(member.name) is member:
            if self.node.stopping.is_set() or time.monotonic() - since > self.lost_after:
                return False
            self.node.run_once(0.05)
        return robot.lockstep.members.get(member.name) is member

    def _awaited(self, robot: RobotSim, tick: int) -> list[str]:
        """The replacements due to have joined by `tick`."""
        return [n for n, d in robot.down.items() if d.back is not None and d.back <= tick]

    # Waiting

    def _drop_lost(self, robot: RobotSim, tick: int) -> None:
        waited = time.monotonic() - robot.waiting_since
        if waited >= REJOIN_WAIT:
            for name in self._awaited(robot, tick):
                del robot.down[name]
                cause = f"its replacement did not join in {REJOIN_WAIT:g} s"
                print(f"sim: {robot.keys.robot} {name} lost: {cause}", file=sys.stderr)
                detail = {"node": name, "cause": cause}
                event = wire.SimEvent(t=robot.core.t, kind="node-lost", detail=detail)
                self._offer(robot.keys.sim_events, event)
        if waited < self.lost_after:
            return
        lost = robot.lockstep.laggards(tick)
        if robot.via_motors and robot.motors_tick < tick - 1:
            lost += sorted(robot.via_motors)
        for name in lost:
            robot.lockstep.leave(name)
            robot.via_motors.discard(name)
            silent = f"nothing from it in {self.lost_after:g} s"
            print(f"sim: {robot.keys.robot} {name} lost: {silent}", file=sys.stderr)
            detail = {"node": name, "cause": silent}
            event = wire.SimEvent(t=robot.core.t, kind="node-lost", detail=detail)
            self._offer(robot.keys.sim_events, event)

    def _ready(self, robot: RobotSim, tick: int, vehicle: bool) -> bool:
        """Whether the robot's members have answered all that takes effect by the cycle of
        `tick` (with `vehicle`: whether its stand-alone vehicle has answered tick - 1)."""
        if vehicle:
            return robot.motors_tick >= tick - 1 or not robot.via_motors
        return robot.lockstep.ready(tick) and not self._awaited(robot, tick)

    def _wait(self, robot: RobotSim, tick: int, vehicle: bool = False) -> bool:
        """Work until `_ready`; False on a stop."""
        robot.waiting_since = time.monotonic()
        while True:
            self.node.drain()
            self._admit(robot)
            if self._ready(robot, tick, vehicle):
                return True
            if self.node.stopping.is_set():
                return False
            if not self.node.run_once(0.05):
                self._drop_lost(robot, tick)

    def _paced(self, tick: int) -> bool:
        """Wait until the pace has `tick` due (not paused, and its wall time come at the
        speed set), doing the node's work meanwhile; False on a stop."""
        while True:
            with self._pace_lock:
                wait = self.pace.wait(tick * self._dt(), time.monotonic())
            if wait <= 0.0:
                return True
            if self.node.stopping.is_set():
                return False
            self.node.drain()
            for robot in self.robots:
                self._admit(robot)
            self.node.run_once(min(wait, 0.05))

    def _done(self) -> bool:
        if self.node.stopping.is_set():
            return True
        if self.duration is not None and self.tick * self._dt() >= self.duration - 1e-9:
            return True
        ending = [r for r in self.robots if any(m.ends for m in r.lockstep.members.values())]
        return bool(ending) and all(r.lockstep.finished(self.tick) for r in ending)

    def _dt(self) -> float:
        return self.robots[0].core.config.tick

    # Start-up

    def _gather(self) -> bool:
        """Wait for every robot's expected members, then send them tick 0 and wait for
        their answers (a stand-alone vehicle's too: tick 0 is announced every 100 ms until
        it answers); False if stopped."""
        starts = {}
        for robot in self.robots:
            out = robot.core.current()
            starts[robot.keys.robot] = out
            if robot.vehicle is not None:
                with robot.lock:
                    robot.vehicle.step(0, out.encoders)
        announce = 0.0
        sent = set()
        linked, linked_by = False, time.monotonic() + LINK_WAIT
        while not self.node.stopping.is_set():
            self.node.drain()
            waiting = False
            for robot in self.robots:
                self._admit(robot)
                out = starts[robot.keys.robot]
                if not robot.gathered():
                    waiting = True
                    continue
                if robot.via_motors and robot.motors_tick < 0:
                    waiting = True
                    if time.monotonic() >= announce:
                        self._publish(robot, out, None)
                    continue
                if robot.keys.robot not in sent:
                    if not linked:
                        linked = self._linked(linked_by)
                    if not linked:
                        waiting = True
                        continue
                    sent.add(robot.keys.robot)
                    pose = robot.pose
                    if robot.vehicle is not None:
                        pose = robot.vehicle.pose(0)
                        self._publish(robot, out, pose)
                    self._batches(robot, out, pose)
                if any(m.pending for m in robot.lockstep.members.values()):
                    waiting = True  # tick 0's answers take effect before the first cycle
            if time.monotonic() >= announce:
                announce = time.monotonic() + 0.1
            if not waiting:
                if any(r.vehicle is None for r in self.robots):
                    for robot in self.robots:
                        self._forward(robot, 0)
                self.started = True
                return True
            self.node.run_once(0.02)
        return False

    def _linked(self, by: float) -> bool:
        """Whether every session linked to the run's hub (a watcher, a recorder started
        before the run) is linked to the sim too, so that it hears the run from its first
        tick; true without a hub, and once the monotonic time `by` has passed."""
        if self.hub is None or time.monotonic() >= by:
            return True
        me, mine = self.node.peers()
        for answer in self.node.get(self.hub, b"", timeout=0.2):
            try:
                hub = msgspec.json.decode(answer, type=HubPeers)
            except msgspec.ValidationError:
                return True
            return hub.open >= HUB_SETTLE and set(hub.peers) - {me} <= mine
        return False

    def _forward(self, robot: RobotSim, tick: int) -> None:
        """Send the members' commands taking effect by `tick` to the stand-alone vehicle,
        their replies kept for their next batches."""
        due = sorted((a for a in robot.acks if a[0] <= tick), key=lambda a: a[:3])
        self._record_acks(robot, tick)
        for _, _, name, _, ack in due:
            for text in ack.commands:
                answers = self.node.get(robot.keys.cmd, text.encode(), timeout=2.0)
                try:
                    reply = wire.decode(answers[0], wire.Reply)
                except (IndexError, wire.WireError):
                    reply = wire.Reply(ok=False, error=f"no vehicle answered {text!r}")
                robot.replies.setdefault(name, []).append(reply)

    # Running

    def run(self) -> None:
        """Tick until stopped, `duration` sim seconds have passed, or every member that
        ends the run is done."""
        if not self._gather():
            return
        self.clock["first_tick"] = time.time()
        tokens = [self.node.token(robot.keys.alive) for robot in self.robots]
        for robot in self.robots:
            members = ", ".join(sorted(robot.lockstep.members)) or "none"
            self._say(f"{robot.keys.robot}'s clock started; lockstep members: {members}")
        with self._pace_lock:
            self.pace.start(self.tick * self._dt(), time.monotonic())
        try:
            if self.realtime is not None:
                self._run_paced()
            elif all(r.vehicle is not None for r in self.robots):
                self._run_hosted()
            else:
                self._run_external()
        finally:
            for token in tokens:  # the members leave
                token.undeclare()
        for robot in self.robots:
            self._record_ending(robot)
        self.clock["ended"] = time.time()
        self._say(f"clock ended at {self.now:.2f} s: {self._why_ended()}")

    def _why_ended(self) -> str:
        if self.node.stopping.is_set():
            return "stopped"
        if self.duration is not None and self.tick * self._dt() >= self.duration - 1e-9:
            return f"its duration, {self.duration:g} s"
        return "every mission finished"

    def _say(self, what: str) -> None:
        print(f"sim: {what}", file=sys.stderr, flush=True)

    def _run_hosted(self) -> None:
        while not self._done():
            tick = self.tick + 1
            if not self._paced(tick):
                return
            self.now = tick * self._dt()
            ahead = [robot.core.tick() for robot in self.robots]  # while the members work
            for robot, out in zip(self.robots, ahead, strict=True):
                if not self._wait(robot, tick):
                    return
                self._cycle(robot, out)
            self.tick = tick

    def _run_external(self) -> None:
        while not self._done():
            shown = self.tick
            if not self._paced(shown + 1):
                return
            ahead = [robot.core.tick() for robot in self.robots]  # while the vehicles work
            for robot in self.robots:
                if not self._wait(robot, shown + 1, vehicle=True):
                    return
                if shown > 0 and robot.out is not None:
                    self._batches(robot, robot.out, robot.pose)
                if not self._wait(robot, shown + 1):
                    return
                self._forward(robot, shown + 1)
            self.now = (shown + 1) * self._dt()
            for robot, out in zip(self.robots, ahead, strict=True):
                self._publish(robot, out, None)
            self.tick = shown + 1

    def _run_paced(self) -> None:
        """Tick on the wall clock at the pace's speed times real time, waiting for nobody;
        commands act on arrival."""
        while not self._done():
            self.node.drain()
            for robot in self.robots:
                self._admit(robot)
            tick = self.tick + 1
            if not self._paced(tick):
                return
            self.now = tick * self._dt()
            for robot in self.robots:
                out = robot.core.tick()
                if robot.vehicle is not None:
                    self._cycle(robot, out)
                else:
                    self._forward(robot, tick)
                    self._publish(robot, out, None)
                    self._batches(robot, out, robot.pose)
            self.tick = tick


def simulated(
    network: PlaceNetwork,
    robots: Sequence[tuple[str, str, Calibration | None]],
    seed: int,
    world: WorldScript | None,
    hosted: bool,
    expect: set[str],
    config: SimConfig,
) -> list[RobotSim]:
    """Robots (name, start place, its vehicle's calibration) each in its own world, robot i
    seeded seed + i, the world script played in every world; their vehicle controllers
    hosted (with their calibrations) or not. ValueError for an unknown start place."""
    simulated = []
    for index, (name, start, calibration) in enumerate(robots):
        keys = wire.Keys(name)
        pose = start_pose(network, start)
        core = SimCore(network, RobotConfig(), start=pose, seed=seed + index, config=config)
        if world is not None:
            core.schedule(world)
        vehicle = HostedVehicle(VehicleCore(calibration=calibration)) if hosted else None
        simulated.append(RobotSim(keys, core, vehicle, set(expect)))
    return simulated


def serve(
    robots: list[RobotSim],
    options: BusOptions,
    realtime: float | None = None,
    duration: float | None = None,
    recording: Recording | None = None,
    hub: str | None = None,
    restarts: int = 0,
) -> dict[str, float]:
    """The sim node's life: its session open, its robots run until it stops; the wall
    times (epoch s) of its first tick and of its end. `hub`, `restarts`: see SimNode."""
    with Node("sim", robots[0].keys.robot, options) as node:
        sim = SimNode(
            node, robots, realtime, duration, recording=recording, hub=hub, restarts=restarts
        )
        sim.run()
        return sim.clock


def _check(request: wire.LockstepRequest) -> None:
    """WireError naming the field of a lockstep request that is wrong."""
    if request.op not in ("join", "leave", "status"):
        raise wire.WireError(
            f"LockstepRequest.op: {request.op!r}, expected 'join', 'leave' or 'status'"
        )
    if request.via not in ("ack", "motors"):
        raise wire.WireError(f"LockstepRequest.via: {request.via!r}, expected 'ack' or 'motors'")
    if not 1 <= request.every <= MAX_EVERY:
        raise wire.WireError(
            f"LockstepRequest.every: {request.every}, expected 1 to {MAX_EVERY} ticks"
        )
    if not 1 <= request.lag <= MAX_EVERY:
        raise wire.WireError(f"LockstepRequest.lag: {request.lag}, expected 1 to {MAX_EVERY} ticks")
    unknown = [part for part in request.wants if part not in wire.BATCH_PARTS]
    if unknown:
        raise wire.WireError(
            f"LockstepRequest.wants: {unknown[0]!r}, expected some of {', '.join(wire.BATCH_PARTS)}"
        )
    if request.op == "join" and not wire.ROBOT_NAME.match(request.node):
        raise wire.WireError(
            f"LockstepRequest.node: {request.node[:40]!r}, "
            "expected 1-32 letters, digits, '-' or '_'"
        )
