"""ronde's traffic as Foxglove's well-known messages: wire messages in, Foxglove messages out.

The topics, every one in the building's frame (`PlaceNetwork.frame`, "map") or a robot's:
- `/map` (foxglove.SceneUpdate): walls, doors (green open, red closed, redrawn as the sim's
  door events come), places (their radius and name), routes and beacons;
- `/tf` (foxglove.FrameTransforms): map -> `<robot>`, the vehicle's estimate, and
  map -> `<robot>/truth`, the sim's latest ground truth, in one message;
- `/<robot>/robot` (SceneUpdate): the body on the estimate, the 2-sigma ellipse of its
  position covariance, the true body's outline;
- `/<robot>/sonar` (foxglove.LaserScan): the ranges of one sonar report, from the robot's
  origin (each sonar faces outward along its own bearing: ronde.robot.sonar_ring);
- `/<robot>/model` (SceneUpdate): the composite local model's segments;
- `/log` (foxglove.Log): the events `ronde watch` gives a line, goal changes as debug.

Poses (with the latest truth) are translated at most every POSE_EVERY s of sim time; the
rest as it comes. Pure: `Scene` is given keys and payloads and gives (topic, message) pairs, each
stamped with the scene's start (wall-clock ns since the epoch) plus its sim time.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import msgspec
from foxglove.messages import (
    ArrowPrimitive,
    Color,
    CubePrimitive,
    CylinderPrimitive,
    FrameTransform,
    FrameTransforms,
    LaserScan,
    LinePrimitive,
    LinePrimitiveLineType,
    Log,
    LogLevel,
    Point3,
    Pose,
    Quaternion,
    SceneEntity,
    SceneUpdate,
    SpherePrimitive,
    TextPrimitive,
    Timestamp,
    Vector3,
)

from ronde import wire
from ronde.places.model import PlaceNetwork
from ronde.robot import RobotConfig
from ronde.watch import describe, read

POSE_EVERY = 0.2  # s of sim time between two poses (and truths) of a robot: ~ its sonar reports
SIGMAS = 2.0  # the covariance ellipse's, as run.png draws it
MAP, TF, LOG = "/map", "/tf", "/log"
WALL = Color(r=0.13, g=0.13, b=0.13, a=1.0)
OPEN_DOOR = Color(r=0.17, g=0.63, b=0.17, a=1.0)
CLOSED_DOOR = Color(r=0.84, g=0.15, b=0.16, a=1.0)
PLACE = Color(r=0.06, g=0.16, b=0.36, a=0.25)
PLACE_NAME = Color(r=0.06, g=0.16, b=0.36, a=1.0)
ROUTE = Color(r=0.36, g=0.56, b=0.84, a=0.8)
BEACON = Color(r=1.0, g=0.5, b=0.05, a=1.0)
BODY = Color(r=0.2, g=0.45, b=0.9, a=0.7)
TRUTH = Color(r=0.1, g=0.1, b=0.1, a=0.9)
ELLIPSE = Color(r=0.2, g=0.45, b=0.9, a=0.3)
EXPLAINED = (0.5, 0.5, 0.5)  # a model segment the map explains, red green blue
UNEXPLAINED = (0.93, 0.45, 0.0)
LOGGED = {  # the topics of the events `/log` tells
    "sim/events",
    "supervisor/events",
    "supervisor/alarms",
    "supervisor/plan",
    "perception/events",
}
DRAWN = {"vehicle/pose", "sim/truth", "sim/sonar", "perception/model", *LOGGED}
LEVELS = {  # the Log level of a line `ronde watch` prints in each style
    "bold white on red": LogLevel.Warning,
    "bold red": LogLevel.Error,
    "bold yellow": LogLevel.Warning,
}


class Out(NamedTuple):
    """A Foxglove message, its topic and the sim time it is of."""

    topic: str
    message: Any
    t: float


class Segment(msgspec.Struct, kw_only=True):
    """What the picture of a segment of the composite local model needs: its ends, its
    confidence 0..5 and the map surface that explains it, if any."""

    a: tuple[float, float]
    b: tuple[float, float]
    confidence: int = 5
    explained: str | None = None


class Model(msgspec.Struct, kw_only=True):
    """What the picture reads of `perception/model`: its time and segments."""

    t: float
    segments: list[Segment]


def topics(robots: list[str]) -> dict[str, type]:
    """Every topic a scene of these robots sends on, and its message type."""
    kinds: dict[str, type] = {MAP: SceneUpdate, TF: FrameTransforms, LOG: Log}
    for name in robots:
        kinds |= {
            f"/{name}/robot": SceneUpdate,
            f"/{name}/sonar": LaserScan,
            f"/{name}/model": SceneUpdate,
        }
    return kinds


def timestamp(ns: int) -> Timestamp:
    sec, nsec = divmod(ns, 1_000_000_000)
    return Timestamp(sec, nsec)


def yaw(theta: float) -> Quaternion:
    """The rotation by theta about z."""
    return Quaternion(x=0.0, y=0.0, z=math.sin(theta / 2), w=math.cos(theta / 2))


def placed(x: float, y: float, theta: float = 0.0, z: float = 0.0) -> Pose:
    return Pose(position=Vector3(x=x, y=y, z=z), orientation=yaw(theta))


def ellipse(cov: list[list[float]], sigmas: float = SIGMAS) -> tuple[float, float, float]:
    """The position covariance's ellipse at `sigmas` standard deviations: its two diameters
    (major first) and the major axis's direction (the eigen-decomposition of a symmetric
    2x2 matrix, in closed form)."""
    a, b, c = cov[0][0], (cov[0][1] + cov[1][0]) / 2, cov[1][1]
    mean, spread = (a + c) / 2, math.hypot((a - c) / 2, b)
    major, minor = (2 * sigmas * math.sqrt(max(v, 0.0)) for v in (mean + spread, mean - spread))
    return major, minor, math.atan2(2 * b, a - c) / 2


def _line(
    points: list[tuple[float, float]], kind: LinePrimitiveLineType, colour: Color, width: float
) -> LinePrimitive:
    return LinePrimitive(
        type=kind,
        pose=placed(0.0, 0.0),
        thickness=width,
        points=[Point3(x=x, y=y, z=0.0) for x, y in points],
        color=colour,
    )


def _label(text: str, x: float, y: float, colour: Color) -> TextPrimitive:
    return TextPrimitive(
        pose=placed(x, y, z=0.3),
        billboard=True,
        font_size=12.0,
        scale_invariant=True,
        color=colour,
        text=text,
    )


@dataclass
class Robot:
    """What the scene keeps of one robot between messages."""

    name: str
    posed: float = -math.inf  # the sim time of its last pose translated
    truth: bytes = b""  # its latest truth, as it came: decoded only with a pose translated
    body: SceneEntity | None = None  # on its estimate's frame: made once, sent with each pose
    outline: SceneEntity | None = None  # the true body's, on its true frame


@dataclass
class Scene:
    """The building `network` and its robots' traffic, as Foxglove messages."""

    network: PlaceNetwork
    start_ns: int
    robot: RobotConfig = field(default_factory=RobotConfig)
    doors: dict[str, bool] = field(init=False)
    robots: dict[str, Robot] = field(default_factory=dict, init=False)

    def __post_init__(self) -> None:
        self.doors = {name: door.open for name, door in self.network.doors.items()}
        count = len(self.robot.sonars)
        for i, mount in enumerate(self.robot.sonars):
            radial = math.atan2(mount.y, mount.x) % (2 * math.pi)
            if abs(math.remainder(mount.theta - 2 * math.pi * i / count, 2 * math.pi)) > 1e-9 or (
                math.hypot(mount.x, mount.y) > 1e-9
                and abs(math.remainder(radial - mount.theta, 2 * math.pi)) > 1e-9
            ):
                raise ValueError(
                    f"sonar {i}: a scan needs sonars spread evenly in bearing, each facing "
                    "outward along its bearing (ronde.robot.sonar_ring)"
                )

    @property
    def frame(self) -> str:
        return self.network.frame

    def stamp(self, t: float) -> Timestamp:
        return timestamp(self.start_ns + int(max(t, 0.0) * 1e9))

    # The building

    def map(self) -> list[Out]:
        """The whole map, once (and again for a viewer that comes late)."""
        network, at = self.network, self.stamp(0.0)
        walls = [
            point for wall in network.walls for pair in itertools.pairwise(wall) for point in pair
        ]
        routes = []
        for route in network.routes:
            a, b = network.places.get(route.from_), network.places.get(route.to)
            if a is not None and b is not None:
                routes += [(a.x, a.y), (b.x, b.y)]
        places = network.places.values()
        entities = [
            self._entity(
                "walls", at, lines=[_line(walls, LinePrimitiveLineType.LineList, WALL, 0.06)]
            ),
            self._entity(
                "routes", at, lines=[_line(routes, LinePrimitiveLineType.LineList, ROUTE, 0.02)]
            ),
            self._entity(
                "places",
                at,
                cylinders=[
                    CylinderPrimitive(
                        pose=placed(p.x, p.y),
                        size=Vector3(x=2 * p.radius, y=2 * p.radius, z=0.01),
                        bottom_scale=1.0,
                        top_scale=1.0,
                        color=PLACE,
                    )
                    for p in places
                ],
                texts=[_label(name, p.x, p.y, PLACE_NAME) for name, p in network.places.items()],
            ),
            self._entity(
                "beacons",
                at,
                spheres=[
                    SpherePrimitive(
                        pose=placed(b.x, b.y), size=Vector3(x=0.15, y=0.15, z=0.15), color=BEACON
                    )
                    for b in network.beacons.values()
                ],
            ),
        ]
        entities += [self._door(name, at) for name in network.doors]
        return [Out(MAP, SceneUpdate(entities=entities), 0.0)]

    def _entity(
        self, id: str, at: Timestamp, frame: str | None = None, **primitives: Any
    ) -> SceneEntity:
        return SceneEntity(timestamp=at, frame_id=frame or self.frame, id=id, **primitives)

    def _door(self, name: str, at: Timestamp) -> SceneEntity:
        (ax, ay), (bx, by) = self.network.doors[name].segment
        is_open = self.doors[name]
        colour = OPEN_DOOR if is_open else CLOSED_DOOR
        text = f"{name} ({'open' if is_open else 'closed'})"
        return self._entity(
            f"door:{name}",
            at,
            lines=[_line([(ax, ay), (bx, by)], LinePrimitiveLineType.LineStrip, colour, 0.08)],
            texts=[_label(text, (ax + bx) / 2, (ay + by) / 2, colour)],
        )

    # The traffic

    def draws(self, key: str) -> bool:
        """Whether `key` is one whose messages the scene translates."""
        root, _, rest = key.partition("/")
        return root == wire.ROOT and rest.partition("/")[2] in DRAWN

    def take(self, key: str, payload: bytes, t: float | None = None) -> list[Out]:
        """The Foxglove messages of one payload heard on `key` (none for a key it does not
        draw, a pose or truth that comes too soon, or a payload that is no message); `t`,
        when given, is the sim time the payload carries (a pose or truth too soon is then
        not even decoded)."""
        root, _, rest = key.partition("/")
        name, _, topic = rest.partition("/")
        if topic not in DRAWN or root != wire.ROOT:
            return []
        robot = self.robots.get(name)
        if robot is None:
            robot = self.robots[name] = Robot(name)
        if topic == "sim/truth":
            robot.truth = payload
            return []
        if topic == "vehicle/pose" and t is not None and t < robot.posed + POSE_EVERY - 1e-9:
            return []
        try:
            match topic:
                case "vehicle/pose":
                    return self._pose(robot, wire.decode(payload, wire.Pose))
                case "sim/sonar":
                    return self._scan(robot, wire.decode(payload, wire.SonarBatch))
                case "perception/model":
                    return self._model(robot, wire.decode(payload, Model))
                case _ if topic in LOGGED:
                    return self._log(key, payload)
        except wire.WireError:
            return []
        return []

    def _pose(self, robot: Robot, pose: wire.Pose) -> list[Out]:
        if pose.t < robot.posed + POSE_EVERY - 1e-9:
            return []
        robot.posed = pose.t
        at = self.stamp(pose.t)
        moved = FrameTransform(
            timestamp=at,
            parent_frame_id=self.frame,
            child_frame_id=robot.name,
            translation=Vector3(x=pose.x, y=pose.y, z=0.0),
            rotation=yaw(pose.theta),
        )
        major, minor, angle = ellipse(pose.cov)
        robot.body = robot.body or self._body(robot, at)
        covariance = self._entity(
            "covariance",
            at,
            spheres=[
                SpherePrimitive(
                    pose=placed(pose.x, pose.y, angle),
                    size=Vector3(x=max(major, 1e-3), y=max(minor, 1e-3), z=0.01),
                    color=ELLIPSE,
                )
            ],
        )
        transforms, entities = [moved], [robot.body, covariance]
        truth = self._truth(robot, at)
        if truth is not None:
            transforms.append(truth[0])
            entities.append(truth[1])
        return [
            Out(TF, FrameTransforms(transforms=transforms), pose.t),
            Out(f"/{robot.name}/robot", SceneUpdate(entities=entities), pose.t),
        ]

    def _body(self, robot: Robot, at: Timestamp) -> SceneEntity:
        config = self.robot
        centre = config.length / 2 - config.rear_overhang  # of the body, ahead of the axis
        return self._entity(
            "body",
            at,
            frame=robot.name,
            frame_locked=True,
            cubes=[
                CubePrimitive(
                    pose=placed(centre, 0.0, z=0.15),
                    size=Vector3(x=config.length, y=config.width, z=0.3),
                    color=BODY,
                )
            ],
            arrows=[
                ArrowPrimitive(
                    pose=placed(0.0, 0.0, z=0.35),
                    shaft_length=0.6,
                    shaft_diameter=0.05,
                    head_length=0.2,
                    head_diameter=0.15,
                    color=BODY,
                )
            ],
        )

    def _truth(self, robot: Robot, at: Timestamp) -> tuple[FrameTransform, SceneEntity] | None:
        """The robot's latest truth, if it has one: its frame `<robot>/truth` moved, and the
        true body's outline on it."""
        try:
            truth = wire.decode(robot.truth, wire.Truth) if robot.truth else None
        except wire.WireError:
            truth = None
        if truth is None:
            return None
        true_frame = f"{robot.name}/truth"
        moved = FrameTransform(
            timestamp=at,
            parent_frame_id=self.frame,
            child_frame_id=true_frame,
            translation=Vector3(x=truth.x, y=truth.y, z=0.0),
            rotation=yaw(truth.theta),
        )
        if robot.outline is None:
            config = self.robot
            front, rear = config.length - config.rear_overhang, -config.rear_overhang
            half = config.width / 2
            corners = [(front, half), (rear, half), (rear, -half), (front, -half)]
            robot.outline = self._entity(
                "truth",
                at,
                frame=true_frame,
                frame_locked=True,
                lines=[_line(corners, LinePrimitiveLineType.LineLoop, TRUTH, 0.02)],
            )
        return moved, robot.outline

    def _scan(self, robot: Robot, batch: wire.SonarBatch) -> list[Out]:
        """One sonar report as a scan from the robot's origin: a sonar fired in it at its
        mount's distance plus its range, the others (and those that heard nothing) NaN."""
        mounts = self.robot.sonars
        ranges = [math.nan] * len(mounts)
        for fired in batch.ranges:
            if 0 <= fired.sensor < len(mounts) and fired.range is not None:
                mount = mounts[fired.sensor]
                ranges[fired.sensor] = math.hypot(mount.x, mount.y) + fired.range
        count = len(mounts)
        scan = LaserScan(
            timestamp=self.stamp(batch.t),
            frame_id=robot.name,
            pose=placed(0.0, 0.0),
            start_angle=0.0,
            end_angle=2 * math.pi * (count - 1) / count,
            ranges=ranges,
        )
        return [Out(f"/{robot.name}/sonar", scan, batch.t)]

    def _model(self, robot: Robot, model: Model) -> list[Out]:
        points, colours = [], []
        for segment in model.segments:
            r, g, b = EXPLAINED if segment.explained else UNEXPLAINED
            confidence = min(max(segment.confidence, 0), 5)
            shade = Color(r=r, g=g, b=b, a=0.3 + 0.7 * confidence / 5)
            points += [
                Point3(x=segment.a[0], y=segment.a[1], z=0.05),
                Point3(x=segment.b[0], y=segment.b[1], z=0.05),
            ]
            colours += [shade, shade]
        segments = LinePrimitive(
            type=LinePrimitiveLineType.LineList,
            pose=placed(0.0, 0.0),
            thickness=0.05,
            points=points,
            color=Color(r=UNEXPLAINED[0], g=UNEXPLAINED[1], b=UNEXPLAINED[2], a=1.0),
            colors=colours,
        )
        entity = self._entity("model", self.stamp(model.t), lines=[segments])
        return [Out(f"/{robot.name}/model", SceneUpdate(entities=[entity]), model.t)]

    def _log(self, key: str, payload: bytes) -> list[Out]:
        sample = read(key, payload)
        said = describe(sample) if sample.message is not None else None
        if said is None:
            return []
        text, style = said
        out: list[Out] = []
        match sample.message:
            case wire.SimEvent(kind="door", detail=detail) if detail.get("door") in self.doors:
                self.doors[detail["door"]] = bool(detail.get("open"))
                at = self.stamp(sample.message.t)
                door = self._door(detail["door"], at)
                out.append(Out(MAP, SceneUpdate(entities=[door]), sample.message.t))
            case wire.SupervisorEvent(kind="goal"):
                style = "debug"
        level = LogLevel.Debug if style == "debug" else LEVELS.get(style, LogLevel.Info)
        t = sample.t or 0.0
        name = f"{sample.key.robot}/{sample.key.node}"
        out.append(Out(LOG, Log(timestamp=self.stamp(t), level=level, message=text, name=name), t))
        return out
