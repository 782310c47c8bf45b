"""The wire contract: every key expression and every message type ronde puts on zenoh.

Keys are ``ronde/<robot>/<node>/<topic>`` (docs/wire.md §1). Messages are msgspec Structs sent
as JSON, each with a version field ``v``; times ``t`` are sim seconds, lengths metres,
angles radians. Programs that do not import ronde read and send these by the same rules.
Decoding refuses what is well formed but implausible the same way on every node: a negative
time or tick, an empty or over-long kind or name (64 characters), a covariance that is not
3 x 3, a negative range.
"""

from __future__ import annotations

import re
from typing import Annotated, Any, TypeVar

import msgspec

WIRE_VERSION = 1
ROOT = "ronde"
MAX_PAYLOAD = 64 * 1024
ROBOT_NAME = re.compile(r"^[A-Za-z0-9_-]{1,32}$")
NODES = (
    "sim",
    "vehicle",
    "perception",
    "supervisor",
    "run",
)  # a robot's keys: ROOT/<robot>/<node>/...
RUN_PEERS = f"{ROOT}/run/peers"  # queryable: the ids of the sessions linked to a run's hub
CONTROLS = f"{ROOT}/*/sim/control"  # every robot's sim/control: a sim's or a replay's clock


Time = Annotated[float, msgspec.Meta(ge=0.0)]  # sim s since the run's clock started
Tick = Annotated[int, msgspec.Meta(ge=0)]
Count = Annotated[int, msgspec.Meta(ge=1)]
Period = Annotated[float, msgspec.Meta(gt=0.0, le=10.0)]  # s of one tick
Word = Annotated[str, msgspec.Meta(min_length=1, max_length=64)]  # a kind, node, task, name
Row = Annotated[list[float], msgspec.Meta(min_length=3, max_length=3)]
Covariance = Annotated[list[Row], msgspec.Meta(min_length=3, max_length=3)]  # of (x, y, theta)
Row2 = Annotated[list[float], msgspec.Meta(min_length=2, max_length=2)]
Covariance2 = Annotated[list[Row2], msgspec.Meta(min_length=2, max_length=2)]  # of (rho, alpha)


def by_node(scope: str) -> list[str]:
    """The key expression `scope` as one per node of NODES where it spans several
    (`ronde/**`, `ronde/r1/**`, `ronde/r1/*/events`), else itself: the same keys, heard
    where an access control allows subscribers per node prefix only."""
    parts = scope.split("/")
    if parts[0] != ROOT or len(parts) < 2:
        return [scope]
    if parts[1:] == ["**"]:
        parts = [ROOT, "*", "*", "**"]
    elif parts[2:] == ["**"]:
        parts = [ROOT, parts[1], "*", "**"]
    if len(parts) < 4 or parts[2] != "*":
        return [scope]
    return ["/".join([ROOT, parts[1], node, *parts[3:]]) for node in NODES]


class WireError(ValueError):
    """A payload that is not a valid message of the expected type."""


class Keys:
    """The key expressions of one robot's namespace."""

    def __init__(self, robot: str = "r1") -> None:
        if not ROBOT_NAME.match(robot):
            raise WireError(f"robot name {robot!r}: expected 1-32 letters, digits, '-' or '_'")
        self.robot = robot
        base = f"{ROOT}/{robot}"
        self.sim = f"{base}/sim/**"
        self.clock = f"{base}/sim/clock"
        self.encoders = f"{base}/sim/encoders"
        self.sonar = f"{base}/sim/sonar"
        self.beacons = f"{base}/sim/beacons"
        self.truth = f"{base}/sim/truth"
        self.sim_events = f"{base}/sim/events"
        self.doors = f"{base}/sim/doors"
        self.lockstep = f"{base}/sim/lockstep"
        self.control = f"{base}/sim/control"  # pause, resume, speed: the sim's or a replay's
        self.alive = f"{base}/sim/alive"  # a liveliness token the sim holds while its clock runs
        self.acks = f"{base}/sim/ack/*"
        self.batches = f"{base}/sim/batch/*"
        self.cmd = f"{base}/vehicle/cmd"
        self.pose = f"{base}/vehicle/pose"
        self.motors = f"{base}/vehicle/motors"
        self.vehicle_events = f"{base}/vehicle/events"
        self.perception_events = f"{base}/perception/events"
        self.model = f"{base}/perception/model"
        self.free = f"{base}/perception/free"
        self.near = f"{base}/perception/near"
        self.supervisor_events = f"{base}/supervisor/events"
        self.alarms = f"{base}/supervisor/alarms"
        self.mission = f"{base}/supervisor/mission"
        self.plan = f"{base}/supervisor/plan"
        self.run = f"{base}/run/description"
        self.all = f"{base}/**"

    def ack(self, node: str) -> str:
        """Where `node` acknowledges lockstep ticks."""
        return f"{ROOT}/{self.robot}/sim/ack/{node}"

    def batch(self, node: str) -> str:
        """Where the sim sends lockstep member `node` its batches."""
        return f"{ROOT}/{self.robot}/sim/batch/{node}"


class Message(msgspec.Struct, kw_only=True, tag_field="v", tag=WIRE_VERSION):
    """Base of every wire message: its version is the JSON field ``v``, always written."""


class Clock(Message, kw_only=True):
    t: Time
    tick: Tick
    dt: Period


class Encoders(Message, kw_only=True):
    """Cumulative encoder counts of the left and right power wheels."""

    t: Time
    left: int
    right: int


class Motors(Message, kw_only=True):
    """Wheel rim speed orders (m/s) for the left and right power wheels."""

    t: Time
    left: float
    right: float


class SonarRange(msgspec.Struct, kw_only=True):
    """One firing of one sonar: `range` is None where no echo came back."""

    t: Time
    sensor: Annotated[int, msgspec.Meta(ge=0, le=255)]
    range: Annotated[float, msgspec.Meta(ge=0.0)] | None


class SonarBatch(Message, kw_only=True):
    t: Time
    ranges: list[SonarRange]


class BeaconSighting(msgspec.Struct, kw_only=True):
    beacon: Word
    range: Annotated[float, msgspec.Meta(ge=0.0)]
    bearing: float


class BeaconBatch(Message, kw_only=True):
    t: Time
    sightings: list[BeaconSighting]


class Truth(Message, kw_only=True):
    """Ground truth, for scoring and pictures only: no control logic reads it."""

    t: Time
    x: float
    y: float
    theta: float
    v_s: float = 0.0
    v_theta: float = 0.0


class SimEvent(Message, kw_only=True):
    """Something the world did: a collision, a door opening or closing."""

    t: Time
    kind: Word
    detail: dict[str, Any] = {}


class VehicleEvent(Message, kw_only=True):
    """Something the vehicle controller did on its own: stopped for want of a supervisor."""

    t: Time
    kind: Word
    detail: dict[str, Any] = {}


class DoorCommand(Message, kw_only=True):
    door: Word
    open: bool


class Pose(Message, kw_only=True):
    """The vehicle controller's odometric estimate, published every cycle."""

    t: Time
    x: float
    y: float
    theta: float
    cov: Covariance
    v_s: float
    v_theta: float
    move_state: Word
    turn_state: Word


BATCH_PARTS = ("pose", "poses", "sonar", "beacons", "truth", "events", "percepts")


class LockstepRequest(Message, kw_only=True):
    """Join or leave the sim's lockstep: `op` is "join" or "leave" ("status" asks the sim
    for its tick and time, answered in a Reply, and changes nothing).

    A member (`via` "ack") gets one Batch on `sim/batch/<node>` on each of its ticks, with
    the parts it `wants` (BATCH_PARTS), and answers each with one Ack. It acts on ticks n,
    2n, ... for `every` n, or on the ticks its acks ask for (`Ack.wake`); the vehicle
    commands of its Ack for tick k take effect `lag` ticks later, before the vehicle's
    cycle of tick k + lag, so the sim may run up to `lag` - 1 ticks ahead of it (a lag
    longer than `every`: with batches outstanding, whose commands take effect after the
    member has seen the next). With `ends`, the sim stops once every such member has
    acknowledged a tick with `done`. The stand-alone vehicle (`via` "motors") acknowledges
    each tick with its wheel orders stamped with the tick's time instead.

    `session` names the process asking (its zenoh session's id): a join repeated by the
    session that holds the name (its reply was lost) changes nothing, a join from another
    session replaces the member, and a leave from another session is ignored. The join's
    Reply names the first tick whose batch is the new member's (`first`): a batch of an
    earlier tick was sent to the process it replaces."""

    op: Word
    node: Word
    via: str = "ack"
    every: Count = 1  # the member acts on every n-th tick (unless it asks to be woken)
    lag: Count = 1  # ticks between the tick it acts on and its commands taking effect
    wants: list[str] = []  # the parts of its batches, from BATCH_PARTS
    ends: bool = False  # its `done` ends the run
    session: Annotated[str, msgspec.Meta(max_length=64)] = ""  # the asking process's zenoh
    # session id; "": none named, every join is a new one


PACE_OPS = ("pause", "resume", "speed", "status")
PACINGS = ("lockstep", "realtime", "replay")


class SimControl(Message, kw_only=True, omit_defaults=True):
    """Asked of `sim/control`: "pause" the clock, "resume" it, set its "speed" (times real
    time; 0: as fast as it goes, a lockstep sim's members or a replay's network allowing),
    or "status" (changes nothing). A replay answers it for the robots it replays."""

    op: Word
    speed: Annotated[float, msgspec.Meta(ge=0.0, le=1000.0)] | None = None


class SimPace(Message, kw_only=True):
    """The answer of `sim/control`: the clock's pace after the request (`ok` false and the
    `error`, and nothing changed, for a request that is wrong)."""

    ok: bool
    error: str | None = None
    pacing: str = "lockstep"  # one of PACINGS: how the clock is kept
    paused: bool = False
    speed: Annotated[float, msgspec.Meta(ge=0.0)] = 0.0  # times real time; 0: unpaced
    t: Time = 0.0  # sim s of the last tick done (a replay's: of the last message out)


class PerceptionEvent(Message, kw_only=True, omit_defaults=True):
    """Something perception noticed, at (x, y) in the building's frame, from the estimated
    pose: an unexpected object ("obstacle"), a moving one ("intruder"), a confident
    unexplained segment across a route of the map ("route-blocked", detail: "route" [from,
    to], "segment" id, "along" m from the route's start), a door the model sees closed where
    the map says open ("door-closed", detail: "door" name, "route" [from, to]), a robot not
    where its estimate says ("kidnap", detail: "gated", "passed", "turns"), the pose found
    after a kidnap, to which the vehicle is reset ("relocalized", detail: "from", "to",
    "score", "estimate_score", "second_score"), or none found ("lost", detail: "from",
    "why", "score", "estimate_score")."""

    t: Time
    kind: Word
    x: float
    y: float
    detail: dict[str, Any] = {}


class ModelSegment(msgspec.Struct, kw_only=True, omit_defaults=True):
    """One segment of the composite local model (paper §3, docs/design.md §3.6): its line
    n . (p - c) = rho, n = (cos alpha, sin alpha) pointing away from where it was heard
    from, the covariance of (rho, alpha), its ends, and its confidence 0..5; `explained`
    names the map surface that explains it ("wall:<i>.<j>", "door:<name>"), if any."""

    id: Tick
    c: tuple[float, float]
    rho: float
    alpha: float
    cov: Covariance2
    a: tuple[float, float]
    b: tuple[float, float]
    confidence: Annotated[int, msgspec.Meta(ge=0, le=5)]
    explained: str | None = None


class PerceptionModel(Message, kw_only=True):
    """The composite local model at time t."""

    t: Time
    segments: list[ModelSegment]


class FreeDistanceQuery(Message, kw_only=True, omit_defaults=True):
    """Asked of `perception/free` (§2.4's interface procedure): how far is free along the
    ray from (x, y) in direction theta (rad) for a body `width` m wide, up to `reach` m;
    `obstacles_only` ignores model segments that a map surface explains. Answered from
    the model after the latest perception cycle, or, given `at` (sim s), the latest at or
    before it: a lockstep member naming its tick's time gets a reproducible answer."""

    x: float
    y: float
    theta: float
    width: float
    reach: float
    obstacles_only: bool = False
    at: Time | None = None


class FreeDistance(Message, kw_only=True, omit_defaults=True):
    """The answer of `perception/free` at model time t: the free `distance` (m), the model
    segment met first (`blocked_by`, None when free to reach) and the map surface that
    explains it, if any."""

    t: Time
    distance: Annotated[float, msgspec.Meta(ge=0.0)]
    blocked_by: int | None = None
    explained: str | None = None


class NearQuery(Message, kw_only=True, omit_defaults=True):
    """Asked of `perception/near`: the model segments within `radius` m of (x, y), from
    the model of the latest perception cycle (at or before sim time `at`, when given)."""

    x: float
    y: float
    radius: float
    at: Time | None = None


class NearSegments(Message, kw_only=True):
    """The answer of `perception/near` at model time t, nearest first."""

    t: Time
    segments: list[ModelSegment]


class Reply(Message, kw_only=True, omit_defaults=True):
    """A queryable's answer: ``ok``, the ``error`` when not ok, and the command's values."""

    ok: bool
    error: str | None = None
    command: str | None = None
    x: float | None = None
    y: float | None = None
    theta: float | None = None
    cov: Covariance | None = None
    v_s: float | None = None
    v_theta: float | None = None
    d: float | None = None
    speed: float | None = None
    accel: float | None = None
    tick: Tick | None = None
    t: Time | None = None
    first: Tick | None = None  # a lockstep join: the first tick whose batch is the member's


class SupervisorEvent(Message, kw_only=True, omit_defaults=True):
    t: Time
    kind: Word
    task: Word | None = None
    detail: dict[str, Any] = {}


class PlannedSubgoal(msgspec.Struct, kw_only=True, omit_defaults=True):
    """One subgoal of a plan: what the robot does for a stretch of a task (route, wait,
    hold, visit or watch), over which places, planned from `start` to `end`."""

    task: str
    kind: str
    places: list[str]
    start: Time
    end: Time
    distance: float = 0.0  # metres (route)
    region: str | None = None  # visit, watch


class MissionPlan(Message, kw_only=True):
    """The supervisor's advance plan of its mission (paper §2.2), announced once as it
    starts: the subgoals in execution order (watches run alongside), the metres the robot
    will drive and when the last subgoal ends."""

    t: Time
    start_place: str
    distance: float
    duration: float
    subgoals: list[PlannedSubgoal]


class Alarm(Message, kw_only=True):
    t: Time
    event: Word
    region: Word
    x: float
    y: float


class RunInput(msgspec.Struct, kw_only=True):
    """One input file of a run: its path as the run was given it, and its text."""

    file: str
    text: str


class RunRobot(msgspec.Struct, kw_only=True):
    name: str
    start: str
    mission: RunInput


class RunDescription(Message, kw_only=True):
    """What a run flies, with the text of every input: the building, the seed, the world
    script and each robot's start place and mission. A run answers it on `run/description`
    (a queryable) and its recording carries it as the attachment `run.json`, so that a
    recording alone can be judged again."""

    places: RunInput
    seed: int
    world: RunInput | None = None
    robots: list[RunRobot]


class Batch(Message, kw_only=True, omit_defaults=True):
    """What the sim sends a lockstep member on one of its ticks: the clock, and the parts
    it wants (LockstepRequest.wants). `poses` holds the vehicle's estimate of every tick
    since the member's last batch ("poses"), or of this tick alone ("pose"), as the vehicle
    holds it now (corrections taken since were applied to the instants they were computed
    for); `sonar` every range fired since its last batch; `beacons` the beacon sensor's
    reading of this tick; `events` the sim's events since its last batch; `percepts` the
    perception events forwarded to it; `replies` the vehicle's answers to the commands of
    its last acks, in order."""

    tick: Tick
    t: Time
    dt: Period
    poses: list[Pose] = []
    sonar: list[SonarRange] = []
    beacons: BeaconBatch | None = None
    truth: Truth | None = None
    events: list[SimEvent] = []
    percepts: list[PerceptionEvent] = []
    replies: list[Reply] = []


class Ack(Message, kw_only=True, omit_defaults=True):
    """A lockstep member's answer to its batch of `tick` (or, bare, a tick acknowledged):
    the vehicle text commands it computed on that tick, in order, and what it reports to
    the sim: perception events (forwarded to the members that want them), supervisor
    events, alarms and its mission's plan (recorded), perception's composite model (recorded
    on `perception/model`), the tick it next needs a batch at (`wake`; None: by its
    cadence), and `done` when it has nothing more to do."""

    node: Word
    tick: Tick
    commands: list[str] = []
    percepts: list[PerceptionEvent] = []
    events: list[SupervisorEvent] = []
    alarms: list[Alarm] = []
    plan: MissionPlan | None = None
    model: PerceptionModel | None = None
    wake: Tick | None = None
    done: bool = False


TOPIC_TYPES: dict[str, type[Message]] = {
    "sim/clock": Clock,
    "sim/encoders": Encoders,
    "sim/sonar": SonarBatch,
    "sim/beacons": BeaconBatch,
    "sim/truth": Truth,
    "sim/events": SimEvent,
    "sim/doors": DoorCommand,
    "vehicle/pose": Pose,
    "vehicle/motors": Motors,
    "vehicle/events": VehicleEvent,
    "perception/events": PerceptionEvent,
    "perception/model": PerceptionModel,
    "supervisor/events": SupervisorEvent,
    "supervisor/alarms": Alarm,
    "supervisor/plan": MissionPlan,
}


def topic_type(key: str) -> type[Message] | None:
    """The message type published on `key` (ronde/<robot>/<node>/<topic>), if it has one."""
    parts = key.split("/")
    if len(parts) == 4 and parts[0] == ROOT:
        return TOPIC_TYPES.get(f"{parts[2]}/{parts[3]}")
    if len(parts) == 5 and parts[0] == ROOT and parts[2:4] == ["sim", "ack"]:
        return Ack
    if len(parts) == 5 and parts[0] == ROOT and parts[2:4] == ["sim", "batch"]:
        return Batch
    return None


M = TypeVar("M", bound=msgspec.Struct)

_encoder = msgspec.json.Encoder()
_decoders: dict[type, msgspec.json.Decoder[Any]] = {}


def encode(message: msgspec.Struct) -> bytes:
    """The JSON bytes of a message."""
    return _encoder.encode(message)


def decode(payload: bytes, kind: type[M], limit: int = MAX_PAYLOAD) -> M:
    """Decode and check a message of at most `limit` bytes; raise WireError naming the field
    that is wrong."""
    if len(payload) > limit:
        raise WireError(f"{kind.__name__}: payload of {len(payload)} bytes exceeds {limit}")
    decoder = _decoders.get(kind)
    if decoder is None:
        decoder = _decoders[kind] = msgspec.json.Decoder(kind)
    try:
        return decoder.decode(payload)
    except msgspec.DecodeError as exc:
        raise WireError(f"{kind.__name__}: {exc}") from None
