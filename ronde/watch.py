"""What `ronde watch` makes of the traffic it hears, sample by sample: one readable line per
event (goal changes, plans, alarms, percepts, route costs, vehicle commands and refusals,
doors, collisions, intruders), coloured by robot, node and topic; the high-rate topics
(clock, encoders, sonar, beacons, truth, poses, wheel orders, lockstep traffic) folded into
one status line per robot; one line, raw, for a payload that is no ronde message; one JSON
object per sample for other tools. Pure: it is given keys and payloads, and gives text.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import msgspec
from rich.text import Text

from ronde import wire
from ronde.recorder import NEW_RUN

HIGH_RATE = {
    "sim/clock",
    "sim/encoders",
    "sim/sonar",
    "sim/beacons",
    "sim/truth",
    "vehicle/pose",
    "vehicle/motors",
}
LOCKSTEP = ("sim/ack/", "sim/batch/")  # a member's batches and acknowledgements, every cycle
FOLDED_COMMANDS = ("CorrectPos", "alive")  # sent on most ticks: a line each would flood the watch
NODE_STYLES = {
    "sim": "cyan",
    "vehicle": "green",
    "perception": "magenta",
    "supervisor": "yellow",
    "run": "blue",
}
ROBOT_STYLES = ("bold bright_white", "bold bright_cyan", "bold bright_magenta", "bold bright_green")
SHOWN = 160  # characters of a payload quoted on one line


@dataclass(frozen=True)
class Key:
    """A key's parts: ronde/<robot>/<node>/<topic>, topic possibly several chunks; a key
    outside ronde's has no robot and no node, and is all topic."""

    text: str
    robot: str | None
    node: str | None
    topic: str

    @classmethod
    def parse(cls, key: str) -> Key:
        parts = key.split("/")
        if len(parts) >= 4 and parts[0] == wire.ROOT:
            return cls(key, parts[1], parts[2], "/".join(parts[3:]))
        return cls(key, None, None, key)

    @property
    def path(self) -> str:
        """node/topic, or the whole key outside ronde's."""
        return f"{self.node}/{self.topic}" if self.node is not None else self.topic

    def high_rate(self) -> bool:
        path = self.path
        return self.node is not None and (path in HIGH_RATE or path.startswith(LOCKSTEP))


@dataclass(frozen=True)
class Filter:
    """Which samples to show: of these robots, nodes and topics (a topic also admits the
    chunks below it: `ack` admits `ack/supervisor`); an empty set admits every one."""

    robots: frozenset[str] = frozenset()
    nodes: frozenset[str] = frozenset()
    topics: frozenset[str] = frozenset()

    def admits(self, key: Key) -> bool:
        if (self.robots or self.nodes) and key.robot is None:
            return False
        return (
            (not self.robots or key.robot in self.robots)
            and (not self.nodes or key.node in self.nodes)
            and (not self.topics or any(_under(key.topic, topic) for topic in self.topics))
        )

    def key_expressions(self) -> list[str]:
        """The key expressions that hear what the filter admits, and no more."""
        if not (self.robots or self.nodes or self.topics):
            return [f"{wire.ROOT}/**"]
        return [
            f"{wire.ROOT}/{robot}/{node}/{topic}"
            for robot in sorted(self.robots) or ["*"]
            for node in sorted(self.nodes) or ["*"]
            for topic in [f"{t}/**" for t in sorted(self.topics)] or ["**"]
        ]


def _under(topic: str, wanted: str) -> bool:
    return topic == wanted or topic.startswith(wanted + "/")


@dataclass(frozen=True)
class Sample:
    """One payload heard on a key: the message it holds (its key's type), or the JSON it
    holds (a key of no type), or what is wrong with it."""

    key: Key
    payload: bytes
    message: wire.Message | None = None
    value: Any = None  # the payload as plain JSON, when it is JSON
    error: str | None = None  # why the payload is no message of its key's type

    @property
    def t(self) -> float | None:
        """The sim time the payload carries."""
        t = self.value.get("t") if isinstance(self.value, dict) else None
        return float(t) if isinstance(t, int | float) and not isinstance(t, bool) else None


def read(key: str, payload: bytes) -> Sample:
    """The sample of `payload` heard on `key`."""
    parsed = Key.parse(key)
    try:
        value = msgspec.json.decode(payload)
    except msgspec.DecodeError:
        return Sample(parsed, payload, error="not JSON")
    kind = wire.topic_type(key)
    if kind is None:
        return Sample(parsed, payload, value=value)
    try:
        message = wire.decode(payload, kind)
    except wire.WireError as exc:
        return Sample(parsed, payload, value=value, error=str(exc))
    return Sample(parsed, payload, message=message, value=value)


def clock(t: float | None) -> str:
    """Sim time as hh:mm:ss.s (blank when the payload carries none)."""
    if t is None or not math.isfinite(t):
        return " " * 10
    tenths = round(t * 10)
    hours, rest = divmod(tenths, 36000)
    minutes, rest = divmod(rest, 600)
    return f"{hours:02d}:{minutes:02d}:{rest // 10:02d}.{rest % 10}"


def _xy(x: float, y: float) -> str:
    return f"({x:.2f}, {y:.2f})"


def _details(detail: dict[str, Any], skip: tuple[str, ...] = ()) -> str:
    return " ".join(f"{k}={_plain(v)}" for k, v in detail.items() if k not in skip)


def _plain(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.3g}"
    if isinstance(value, str):
        return value
    return msgspec.json.encode(value).decode()


def _quoted(payload: bytes) -> str:
    text = repr(payload)
    return text if len(text) <= SHOWN else text[: SHOWN - 3] + "..."


def _supervisor_event(event: wire.SupervisorEvent) -> tuple[str, str]:
    d = event.detail
    task = f" ({event.task})" if event.task else ""
    match event.kind:
        case "goal":
            said = f"goal {d.get('goal')} {d.get('kind')}{task}: {d.get('status')}"
            rest = _details(d, ("goal", "kind", "status"))
            return said + (f"  {rest}" if rest else ""), "default"
        case "mission-finished":
            return "mission finished", "bold green"
        case "cancelled":
            return f"task {event.task} cancelled", "bold yellow"
        case "replan":
            return f"replan {d.get('goal')}{task}: {d.get('blocked')} blocked", "bold yellow"
        case "route-cost":
            said = f"route {d.get('from')}→{d.get('to')} cost ×{_plain(d.get('cost'))}"
            if "half_life" in d:
                said += f", half-life {_plain(d.get('half_life'))} s"
            return said, "yellow"
        case "command-refused":
            return f"vehicle refused {d.get('command')!r}: {d.get('error')}", "bold red"
        case "rules-failed":
            return f"rules failed: {d.get('error')}", "bold red"
        case "rules":
            return f"rules: {d.get('text')}", "dim"
    return f"{event.kind}{task} {_details(d)}".rstrip(), "default"


def _sim_event(event: wire.SimEvent) -> tuple[str, str] | None:
    d = event.detail
    match event.kind:
        case "door":
            return f"door {d.get('door')} {'opened' if d.get('open') else 'closed'}", "bold blue"
        case "collision":
            return f"collision with {d.get('with')} at {_xy(d['x'], d['y'])}", "bold red"
        case "intruder" if d.get("state") == "move":
            return None  # every tick: in the status line
        case "intruder":
            state = {"enter": "enters at", "leave": "leaves at"}.get(str(d.get("state")))
            where = f" {state or d.get('state')} {_xy(d['x'], d['y'])}" if "x" in d else ""
            return f"intruder {d.get('name')}{where}", "bold magenta"
        case "node-lost":
            cause = f" ({d['cause']})" if "cause" in d else ""
            return f"node {d.get('node')} lost{cause}: the sim goes on without it", "bold red"
        case "fault" if d.get("fault") in ("kill", "stall"):
            done = "continued" if d.get("state") == "end" else f"{d.get('fault')}ed"
            return f"fault: {d.get('node')} {done}", "bold red"
        case "fault":
            rest = {k: v for k, v in d.items() if k != "fault"}
            return f"fault: {d.get('fault')} {_details(rest)}".rstrip(), "bold yellow"
        case "restart":
            return (
                f"restart {d.get('count')} of {d.get('node')} ({d.get('cause')}): it joins at "
                f"{clock(float(d.get('joins', 0.0)))}",
                "bold yellow",
            )
    return f"{event.kind} {_details(d)}".rstrip(), "blue"


def _plan(plan: wire.MissionPlan) -> str:
    steps = ", ".join(f"{s.kind} {'→'.join(s.places)}" for s in plan.subgoals)
    return (
        f"plan from {plan.start_place}: {plan.distance:.1f} m, done by {clock(plan.duration)}: "
        f"{steps}"
    )


def _lockstep(sample: Sample) -> tuple[str, str] | None:
    """The vehicle commands an acknowledgement carries (but perception's steady pose
    corrections and the supervisor's heartbeats), and the refusals a batch brings."""
    value = sample.value if isinstance(sample.value, dict) else {}
    commands = [c for c in value.get("commands") or [] if not str(c).startswith(FOLDED_COMMANDS)]
    refused = [r for r in value.get("replies") or [] if isinstance(r, dict) and not r.get("ok")]
    if commands:
        return "vehicle: " + "; ".join(map(str, commands)), "green"
    if refused:
        return "vehicle refused: " + "; ".join(str(r.get("error")) for r in refused), "bold red"
    return None


def describe(sample: Sample) -> tuple[str, str] | None:
    """The line of text an event sample makes, and its style; None for a sample the status
    line holds."""
    message = sample.message
    match message:
        case wire.SupervisorEvent():
            return _supervisor_event(message)
        case wire.Alarm():
            where = _xy(message.x, message.y)
            return f"ALARM {message.event} in {message.region} at {where}", "bold white on red"
        case wire.MissionPlan():
            return _plan(message), "bold"
        case wire.PerceptionEvent():
            rest = _details(message.detail)
            return f"{message.kind} at {_xy(message.x, message.y)}  {rest}".rstrip(), "magenta"
        case wire.SimEvent():
            return _sim_event(message)
        case wire.DoorCommand():
            return f"door {message.door}: {'open' if message.open else 'close'} ordered", "blue"
        case wire.VehicleEvent(kind="stopped"):
            return f"vehicle stopped: {message.detail.get('reason')}", "bold red"
        case wire.VehicleEvent():
            return f"vehicle: {message.kind} {_details(message.detail)}".rstrip(), "green"
    if sample.key.high_rate():
        return _lockstep(sample)
    return msgspec.json.encode(sample.value).decode()[:SHOWN], "default"


def folded(sample: Sample) -> bool:
    """Whether the status line holds the sample: a message on a high-rate topic that makes
    no line of its own."""
    return sample.key.high_rate() and sample.error is None and describe(sample) is None


class Palette:
    """A style for each robot, in the order they are first heard."""

    def __init__(self) -> None:
        self._styles: dict[str, str] = {}

    def robot(self, name: str | None) -> str:
        if name is None:
            return "default"
        if name not in self._styles:
            self._styles[name] = ROBOT_STYLES[len(self._styles) % len(ROBOT_STYLES)]
        return self._styles[name]


def _head(sample: Sample, palette: Palette, t: float | None) -> Text:
    key = sample.key
    line = Text.assemble((clock(t) + " ", "dim"))
    line.append(f"{key.robot or '-':<6} ", style=palette.robot(key.robot))
    line.append(f"{key.path:<20} ", style=NODE_STYLES.get(key.node or "", "default"))
    return line


def event_line(sample: Sample, palette: Palette) -> Text | None:
    """The line of an event sample (a sample that is no message: its raw line)."""
    if sample.error is not None:
        return raw_line(sample, palette)
    said = describe(sample)
    if said is None:
        return None
    text, style = said
    line = _head(sample, palette, sample.t)
    line.append(text, style=style)
    return line


def raw_line(sample: Sample, palette: Palette) -> Text:
    """A payload that is no ronde message, said on one line."""
    kind = wire.topic_type(sample.key.text)
    what = f"not a {kind.__name__} message ({sample.error})" if kind is not None else "not JSON"
    line = _head(sample, palette, sample.t)
    line.append(f"{what}, raw: ", style="yellow")
    line.append(_quoted(sample.payload), style="dim yellow")
    return line


def json_line(sample: Sample) -> str:
    """The sample as one JSON object: its key, its sim time and its payload (a payload that
    is not JSON: null, with why, its size and its first MAX_PAYLOAD bytes as text)."""
    record: dict[str, Any] = {"key": sample.key.text, "time": sample.t, "payload": sample.value}
    if sample.error is not None:
        record["error"] = sample.error
        if sample.value is None:
            record["bytes"] = len(sample.payload)
            record["raw"] = sample.payload[: wire.MAX_PAYLOAD].decode("utf-8", "backslashreplace")
    return msgspec.json.encode(record).decode()


@dataclass
class RobotStatus:
    """The latest of a robot's high-rate topics."""

    t: float | None = None  # the latest sim time heard
    latest: dict[bool, float] = field(default_factory=dict)  # folded or not: the latest t
    tick: int | None = None
    pose: wire.Pose | None = None
    truth: wire.Truth | None = None
    motors: wire.Motors | None = None
    echoes: tuple[int, int] | None = None  # ranges that came back, of those fired
    beacons: int | None = None
    intruders: dict[str, tuple[float, float, bool]] = field(default_factory=dict)


class Status:
    """Every robot's status line, folded from its high-rate samples."""

    def __init__(self) -> None:
        self.robots: dict[str, RobotStatus] = {}

    def update(self, sample: Sample) -> str | None:
        """Fold a sample in; a notice when its robot's sim time went back (a new run). The
        folded samples and the others are compared among themselves: each kind comes in
        order, but a watcher may fold in a later clock before it has the events before it."""
        robot = sample.key.robot
        if robot is None or sample.error is not None:
            return None
        status = self.robots.setdefault(robot, RobotStatus())
        t, notice, kind = sample.t, None, folded(sample)
        if t is None:
            self._fold(status, sample)
            return None
        before = status.latest.get(kind)
        if before is not None and t < before - NEW_RUN:
            notice = f"sim time went back from {clock(before)} to {clock(t)}: a new run"
            self.robots[robot] = status = RobotStatus()
        status.t = t if status.t is None else max(status.t, t)
        status.latest[kind] = max(status.latest.get(kind, t), t)
        self._fold(status, sample)
        return notice

    @staticmethod
    def _fold(status: RobotStatus, sample: Sample) -> None:
        message = sample.message
        match message:
            case wire.Clock():
                status.tick = message.tick
            case wire.Pose():
                status.pose = message
            case wire.Truth():
                status.truth = message
            case wire.Motors():
                status.motors = message
            case wire.SonarBatch():
                back = sum(r.range is not None for r in message.ranges)
                status.echoes = (back, len(message.ranges))
            case wire.BeaconBatch():
                status.beacons = len(message.sightings)
            case wire.SimEvent(kind="intruder"):
                d = message.detail
                if d.get("state") == "leave":
                    status.intruders.pop(str(d.get("name")), None)
                elif "x" in d:
                    at = (float(d["x"]), float(d["y"]), bool(d.get("heard")))
                    status.intruders[str(d.get("name"))] = at

    def lines(self, palette: Palette) -> dict[str, Text]:
        """The line of each robot with a status (one heard on its events alone has none)."""
        found = ((name, self._parts(s)) for name, s in sorted(self.robots.items()))
        return {
            name: self._line(name, self.robots[name], parts, palette)
            for name, parts in found
            if parts
        }

    @staticmethod
    def _line(name: str, s: RobotStatus, parts: list[str], palette: Palette) -> Text:
        line = Text.assemble((clock(s.t) + " ", "dim"), no_wrap=True, overflow="ellipsis")
        line.append(f"{name:<6} ", style=palette.robot(name))
        line.append(" | ".join(parts))
        return line

    @staticmethod
    def _parts(s: RobotStatus) -> list[str]:
        parts = []
        if s.tick is not None:
            parts.append(f"tick {s.tick}")
        if s.pose is not None:
            p = s.pose
            sigma = math.sqrt(max(p.cov[0][0] + p.cov[1][1], 0.0))
            parts.append(
                f"est {_xy(p.x, p.y)} {math.degrees(p.theta):.0f}° ±{sigma:.2f} m "
                f"v {p.v_s:.2f} m/s {p.move_state}/{p.turn_state}"
            )
        if s.truth is not None:
            parts.append(f"true {_xy(s.truth.x, s.truth.y)} {math.degrees(s.truth.theta):.0f}°")
        if s.motors is not None:
            parts.append(f"wheels {s.motors.left:.2f}/{s.motors.right:.2f}")
        if s.echoes is not None:
            parts.append(f"sonar {s.echoes[0]}/{s.echoes[1]}")
        if s.beacons is not None:
            parts.append(f"beacons {s.beacons}")
        for who, (x, y, heard) in sorted(s.intruders.items()):
            parts.append(f"intruder {who} {_xy(x, y)}{' heard' if heard else ''}")
        return parts
