"""World scripts (docs/files.md §4): what the simulated world does on its own, at set
times, written as a YAML list of events:

    - {at: 30, door: d-vision, open: false}
    - {at: 10, box: {x: 5, y: 3, width: 0.6, height: 0.6}}
    - {at: "+1m", intruder: {name: i1, path: [[20, 8], [24, 8]], speed: 0.8, radius: 0.25}}

`at` is sim time: seconds, a clock time like 00:01:30 or an offset like +90s, read as task
files read them (ronde.missions.times). An intruder walks its path at constant speed from
`at` and then leaves the world.

Faults are events too:

    - {at: 40, kill: perception}                       # SIGKILL, no warning
    - {at: 60, stall: {node: supervisor, for: 3}}      # it stops answering, alive
    - {at: 20, sonar-dropout: {for: 10, sensors: [0, 1, 2]}}
    - {at: 30, slip: {for: 5, factor: 0.5}}           # the truth moves half what the wheels turn
    - {at: 50, kidnap: {dx: 1.0, dy: 0, dtheta: 20}}   # the robot is carried (m, m, degrees)

Every mistake is reported at once with file, line, column and field, by the checks that
read place networks (ronde.yamlcheck).
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import msgspec
from ruamel.yaml.comments import CommentedSeq

from ronde.diagnostics import InvalidInput, did_you_mean, read_input
from ronde.missions.times import TimeError, is_time, parse_time
from ronde.places.model import PlaceNetwork, Point
from ronde.robot import RobotConfig
from ronde.yamlcheck import MAX_BYTES, FieldPath, Source, document, dotted, show


class Box(msgspec.Struct, frozen=True, kw_only=True, forbid_unknown_fields=True):
    """An axis-aligned box, centred on (x, y)."""

    x: float
    y: float
    width: float
    height: float


class Intruder(msgspec.Struct, frozen=True, kw_only=True, forbid_unknown_fields=True):
    """Someone walking a polyline at constant speed, seen as a circle."""

    name: str
    path: list[Point]
    speed: float = 0.8  # m/s
    radius: float = 0.25  # m


class DoorEvent(msgspec.Struct, frozen=True, kw_only=True, forbid_unknown_fields=True):
    """A door opens or closes."""

    at: float  # sim s
    door: str
    open: bool


class BoxEvent(msgspec.Struct, frozen=True, kw_only=True, forbid_unknown_fields=True):
    """A box appears."""

    at: float
    box: Box


class IntruderEvent(msgspec.Struct, frozen=True, kw_only=True, forbid_unknown_fields=True):
    """An intruder enters, walks its path and leaves."""

    at: float
    intruder: Intruder


NODES = ("perception", "supervisor")  # the nodes a fault may kill or stall


class KillEvent(msgspec.Struct, frozen=True, kw_only=True, forbid_unknown_fields=True):
    """A node is killed (SIGKILL) without warning."""

    at: float
    kill: str


class Stall(msgspec.Struct, frozen=True, kw_only=True, forbid_unknown_fields=True):
    """A node stops answering for a while, still alive."""

    node: str
    for_: float = msgspec.field(name="for")  # sim s


class StallEvent(msgspec.Struct, frozen=True, kw_only=True, forbid_unknown_fields=True):
    """A node stalls."""

    at: float
    stall: Stall


class Dropout(msgspec.Struct, frozen=True, kw_only=True, forbid_unknown_fields=True):
    """Sonars that hear nothing for a while."""

    for_: float = msgspec.field(name="for")  # sim s
    sensors: list[int] = msgspec.field(default_factory=list)  # indices in the ring; []: all


class DropoutEvent(msgspec.Struct, frozen=True, kw_only=True, forbid_unknown_fields=True):
    """Sonars drop out."""

    at: float
    sonar_dropout: Dropout = msgspec.field(name="sonar-dropout")


class Slip(msgspec.Struct, frozen=True, kw_only=True, forbid_unknown_fields=True):
    """The wheels slip: the robot moves by `factor` of what its wheels turn, the encoders
    counting the turns."""

    for_: float = msgspec.field(name="for")  # sim s
    factor: float


class SlipEvent(msgspec.Struct, frozen=True, kw_only=True, forbid_unknown_fields=True):
    """The floor turns slippery."""

    at: float
    slip: Slip


class Kidnap(msgspec.Struct, frozen=True, kw_only=True, forbid_unknown_fields=True):
    """The robot is carried: its true pose moved in the building's frame."""

    dx: float = 0.0  # m
    dy: float = 0.0  # m
    dtheta: float = 0.0  # degrees, counter-clockwise


class KidnapEvent(msgspec.Struct, frozen=True, kw_only=True, forbid_unknown_fields=True):
    """The robot is kidnapped."""

    at: float
    kidnap: Kidnap


WorldEvent = (
    DoorEvent | BoxEvent | IntruderEvent | KillEvent | StallEvent | DropoutEvent | SlipEvent
) | KidnapEvent
FaultEvent = KillEvent | StallEvent | DropoutEvent | SlipEvent | KidnapEvent
KINDS: dict[str, type[WorldEvent]] = {
    "door": DoorEvent,
    "box": BoxEvent,
    "intruder": IntruderEvent,
    "kill": KillEvent,
    "stall": StallEvent,
    "sonar-dropout": DropoutEvent,
    "slip": SlipEvent,
    "kidnap": KidnapEvent,
}


class WorldScript(msgspec.Struct, frozen=True, kw_only=True):
    """A world's scripted events, in the order written."""

    events: tuple[WorldEvent, ...] = ()


def load_world(path: Path, network: PlaceNetwork) -> WorldScript:
    """Read and validate the world script in the YAML file at `path` against `network`."""
    return parse_world(read_input(path, MAX_BYTES), str(path), network)


def parse_world(text: str, file: str, network: PlaceNetwork) -> WorldScript:
    """Validate the world script written in `text`; `file` names it in diagnostics."""
    root = document(text, file, CommentedSeq, "a list of world events")
    return world_from_data(root, file, network)


def world_from_data(
    node: CommentedSeq, file: str, network: PlaceNetwork, field: FieldPath = ()
) -> WorldScript:
    """The world script in a round-trip YAML list, such as a scenario's `world`; its
    diagnostics name `file`, the node's own positions and fields below `field`."""
    source = Source(file)
    data = source.plain(node, field)
    events = []
    names: dict[str, int] = {}  # intruder name -> index of its event
    for index, item in enumerate(data):
        event = _event(source, item, (*field, index), network)
        if isinstance(event, IntruderEvent):
            first = names.setdefault(event.intruder.name, index)
            if first != index:
                source.report(
                    (*field, index, "intruder", "name"),
                    f"intruder {event.intruder.name!r} is already given by"
                    f" {dotted((*field, first))}",
                )
        if event is not None:
            events.append(event)
    if source.diagnostics:
        raise InvalidInput(source.diagnostics)
    return WorldScript(events=tuple(events))


def _event(
    source: Source, item: object, path: FieldPath, network: PlaceNetwork
) -> WorldEvent | None:
    """The event an item of the list describes; None (with diagnostics) if it is wrong."""
    if not isinstance(item, dict):
        source.report(path, f"expected a mapping for a world event, got {show(item)}")
        return None
    kinds = [kind for kind in KINDS if kind in item]
    if not kinds:
        unknown = [str(key) for key in item if key != "at"]
        hint = did_you_mean(unknown[0], KINDS, list_known=False) if unknown else ""
        source.report(path, f"an event needs one of: {', '.join(KINDS)}{hint}")
        return None
    if len(kinds) > 1:
        source.report(
            (*path, kinds[1]),
            f"an event does one thing: give {kinds[0]!r} and {kinds[1]!r} as two events",
            key=True,
        )
        return None
    fields = dict(item)
    fits = True
    if "at" in fields:
        at = _at(fields["at"])
        if isinstance(at, str):
            source.report((*path, "at"), at)
            fits, at = False, 0.0
        fields["at"] = at
    kind = KINDS[kinds[0]]
    if not source.check(fields, kind, path):
        return None
    event = msgspec.convert(fields, kind, strict=True)
    return event if _sound(source, event, path, network) and fits else None


def _sound(source: Source, event: WorldEvent, path: FieldPath, network: PlaceNetwork) -> bool:
    """The rules beyond types: known doors, boxes and intruders of positive size, paths
    that go somewhere, faults that can happen."""
    problems: list[tuple[FieldPath, str]] = []
    if isinstance(event, DoorEvent) and event.door not in network.doors:
        hint = did_you_mean(event.door, list(network.doors)) or " (it has no doors)"
        problems.append((("door",), f"unknown door {event.door!r} in {network.name}{hint}"))
    elif isinstance(event, BoxEvent):
        for name in ("width", "height"):
            problems += _positive(("box", name), getattr(event.box, name))
    elif isinstance(event, IntruderEvent):
        intruder = event.intruder
        problems += _positive(("intruder", "speed"), intruder.speed)
        problems += _positive(("intruder", "radius"), intruder.radius)
        if len(intruder.path) < 2:
            count = len(intruder.path)
            problems.append((("intruder", "path"), f"a path needs two or more points, got {count}"))
        elif _length(intruder.path) == 0.0:
            problems.append((("intruder", "path"), "the path has no length: its points coincide"))
    else:
        problems += _fault(event, len(RobotConfig().sonars))
    for field, message in problems:
        source.report((*path, *field), message)
    return not problems


def _fault(event: WorldEvent, sonars: int) -> list[tuple[FieldPath, str]]:
    """The rules of fault events beyond types: known nodes, positive durations, sensors of
    the ring, a slip factor from 0 to 1."""
    problems: list[tuple[FieldPath, str]] = []
    node: tuple[FieldPath, str] | None = None
    if isinstance(event, KillEvent):
        node = (("kill",), event.kill)
    elif isinstance(event, StallEvent):
        node = (("stall", "node"), event.stall.node)
        problems += _positive(("stall", "for"), event.stall.for_)
    elif isinstance(event, DropoutEvent):
        dropout = event.sonar_dropout
        problems += _positive(("sonar-dropout", "for"), dropout.for_)
        for i, sensor in enumerate(dropout.sensors):
            if not 0 <= sensor < sonars:
                expected = f"expected a sonar of the ring, 0 to {sonars - 1}, got {sensor}"
                problems.append((("sonar-dropout", "sensors", i), expected))
    elif isinstance(event, SlipEvent):
        problems += _positive(("slip", "for"), event.slip.for_)
        if not 0 <= event.slip.factor <= 1:
            expected = f"expected a factor from 0 to 1, got {event.slip.factor!r}"
            problems.append((("slip", "factor"), expected))
    if node is not None and node[1] not in NODES:
        field, name = node
        hint = did_you_mean(name, NODES, list_known=False)
        problems.append((field, f"expected a node: {' or '.join(NODES)}, got {name!r}{hint}"))
    return problems


def _positive(field: FieldPath, value: float) -> list[tuple[FieldPath, str]]:
    return [] if value > 0 else [(field, f"must be positive, got {value!r}")]


def _length(path: list[Point]) -> float:
    return sum(math.dist(a, b) for a, b in itertools.pairwise(path))


def _at(value: object) -> float | str:
    """Sim seconds from an event's `at`, else what is wrong with it."""
    expected = "expected seconds, a time like 00:01:30 or an offset like +90s"
    if isinstance(value, int | float) and not isinstance(value, bool):
        if not math.isfinite(value) or value < 0:
            return f"expected seconds from the start, 0 or more, got {value!r}"
        return float(value)
    if not isinstance(value, str):
        return f"{expected}, got {show(value)}"
    if not is_time(value.strip()):
        return f"{expected}, got {value!r}"
    try:
        return parse_time(value.strip())
    except TimeError as exc:
        return exc.problems[0][1]
