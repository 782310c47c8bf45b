"""What the web view shows, folded from the traffic: the building (walls, doors as the sim
last said, places, routes, beacons), each robot's sim time, estimated pose with its 2-sigma
covariance ellipse, true pose, latest sonar echoes (placed from the estimate, as the robot
believes they lie), composite model segments, the status of each task of its mission (and
so the colour of the places it concerns), the event log (the lines `ronde watch` prints,
goal changes only when dispatched or judged) and the clock's pace as `sim/control` tells it.

Pure: `View` is given keys and payloads, and gives plain JSON-able dicts; a robot whose
clock goes back (a new run, or a replay after the run: recorder.NEW_RUN) starts over, and
asks for its building again; events may come before the building does (a lockstep run is
fast), and the doors they open and close are kept for it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from ronde import wire
from ronde.foxglove.scene import ellipse
from ronde.places.model import PlaceNetwork
from ronde.recorder import NEW_RUN
from ronde.robot import RobotConfig, SonarMount
from ronde.watch import Sample, describe, read

LOG_KEPT = 500  # lines of the event log kept for a page that opens late
LOGGED = {
    "sim/events",
    "supervisor/events",
    "supervisor/alarms",
    "supervisor/plan",
    "perception/events",
}
FOLDED = {"sim/clock", "vehicle/pose", "sim/truth", "sim/sonar", "perception/model"}
HEARD = tuple(sorted(LOGGED | FOLDED))  # a robot's topics the view subscribes to
LOGGED_GOALS = {"dispatched", "evaluated"}  # the goal changes the log tells


def building(network: PlaceNetwork) -> dict[str, Any]:
    """The building as the page draws it, in its own frame (metres)."""
    places = network.places
    return {
        "name": network.name,
        "walls": [[list(point) for point in wall] for wall in network.walls],
        "doors": {name: [list(p) for p in door.segment] for name, door in network.doors.items()},
        "places": {name: {"x": p.x, "y": p.y, "radius": p.radius} for name, p in places.items()},
        "routes": [
            [[places[r.from_].x, places[r.from_].y], [places[r.to].x, places[r.to].y]]
            for r in network.routes
            if r.from_ in places and r.to in places
        ],
        "beacons": [[b.x, b.y] for b in network.beacons.values()],
    }


def echoes(
    pose: wire.Pose, ranges: list[wire.SonarRange], mounts: tuple[SonarMount, ...]
) -> list[list[float]]:
    """Where each echo of a sonar report lies in the building's frame, from the estimated
    pose: the mount's position plus the range along its bearing, turned and moved by the
    pose."""
    c, s = math.cos(pose.theta), math.sin(pose.theta)
    found = []
    for fired in ranges:
        if fired.range is None or not 0 <= fired.sensor < len(mounts):
            continue
        mount = mounts[fired.sensor]
        x = mount.x + fired.range * math.cos(mount.theta)
        y = mount.y + fired.range * math.sin(mount.theta)
        found.append([pose.x + c * x - s * y, pose.y + s * x + c * y])
    return found


def task_status(goals: dict[str, dict[str, Any]], cancelled: bool) -> str:
    """A task's status from its goals' latest states (goal events): failed once one is
    judged failed (or the task was cancelled), done once every one is judged done, active
    once one is dispatched, else planned."""
    if cancelled or any(g.get("verdict") == "failed" for g in goals.values()):
        return "failed"
    if goals and all(g.get("status") == "evaluated" for g in goals.values()):
        return "done"
    if any(g.get("status") in ("dispatched", "finished", "evaluated") for g in goals.values()):
        return "active"
    return "planned"


def places_of(plan: wire.MissionPlan) -> dict[str, list[str]]:
    """The places each task of a plan concerns: where its routes lead, what it holds at,
    visits and watches."""
    found: dict[str, list[str]] = {}
    for subgoal in plan.subgoals:
        places = subgoal.places[-1:] if subgoal.kind == "route" else subgoal.places
        kept = found.setdefault(subgoal.task, [])
        kept += [place for place in places if place not in kept]
    return found


@dataclass
class RobotView:
    """What the view keeps of one robot."""

    name: str
    t: float = 0.0
    pose: wire.Pose | None = None
    truth: wire.Truth | None = None
    echoes: list[list[float]] = field(default_factory=list)
    segments: list[dict[str, Any]] = field(default_factory=list)
    places: dict[str, list[str]] = field(default_factory=dict)  # of each task, from the plan
    goals: dict[str, dict[str, dict[str, Any]]] = field(default_factory=dict)  # task: goal: ...
    cancelled: set[str] = field(default_factory=set)
    finished: bool = False

    def tasks(self) -> dict[str, str]:
        names = sorted(self.places.keys() | self.goals.keys() | self.cancelled)
        return {
            task: task_status(self.goals.get(task, {}), task in self.cancelled) for task in names
        }

    def shown(self) -> dict[str, Any]:
        pose = self.pose
        estimate = None
        if pose is not None:
            major, minor, angle = ellipse(pose.cov)
            estimate = {
                "x": pose.x,
                "y": pose.y,
                "theta": pose.theta,
                "ellipse": [major, minor, angle],
            }
        truth = self.truth
        tasks = self.tasks()
        return {
            "t": self.t,
            "pose": estimate,
            "truth": None if truth is None else {"x": truth.x, "y": truth.y, "theta": truth.theta},
            "echoes": self.echoes,
            "segments": self.segments,
            "tasks": tasks,
            "places": {
                place: status
                for task, status in tasks.items()
                for place in self.places.get(task, [])
            },
            "finished": self.finished,
        }


@dataclass
class View:
    """The view of a network's robots, folded sample by sample."""

    robot: RobotConfig = field(default_factory=RobotConfig)
    map: dict[str, Any] | None = None  # building()'s, once a run has described it
    doors: dict[str, bool] = field(default_factory=dict)  # the building's, as last said
    moved: dict[str, bool] = field(default_factory=dict)  # the doors the run's events moved
    robots: dict[str, RobotView] = field(default_factory=dict)
    log: list[dict[str, Any]] = field(default_factory=list)
    logged: int = 0  # lines ever logged: the sequence number of the next
    pace: dict[str, Any] | None = None  # the latest SimPace heard, as JSON
    unbuilt: set[str] = field(default_factory=set)  # robots whose building is still to ask
    version: int = 0  # bumped with every change the page should see
    map_version: int = 0

    def described(self, network: PlaceNetwork) -> None:
        """The building of the run a robot flies (its `run/description`), and the body the
        robots are drawn with."""
        config = self.robot
        body = {"length": config.length, "width": config.width, "rear": config.rear_overhang}
        self.map = building(network) | {"body": body}
        self.doors = {name: door.open for name, door in network.doors.items()}
        self.doors |= {name: is_open for name, is_open in self.moved.items() if name in self.doors}
        self.unbuilt.clear()
        self.map_version += 1
        self.version += 1

    def paced(self, pace: wire.SimPace | None) -> None:
        """The clock's pace as `sim/control` answered (None: nothing answered)."""
        shown = None
        if pace is not None:
            shown = {"pacing": pace.pacing, "paused": pace.paused, "speed": pace.speed}
        if shown != self.pace:
            self.pace = shown
            self.version += 1

    def take(self, key: str, payload: bytes) -> None:
        """Fold one payload heard on `key` (a payload that is no message is ignored)."""
        parts = key.split("/")
        if len(parts) != 4 or parts[0] != wire.ROOT or not wire.ROBOT_NAME.match(parts[1]):
            return
        topic = f"{parts[2]}/{parts[3]}"
        if topic not in FOLDED and topic not in LOGGED:
            return
        sample = read(key, payload)
        message = sample.message
        if message is None:
            return
        robot = self._robot(parts[1], message.t if isinstance(message, wire.Clock) else None)
        self.version += 1
        match message:
            case wire.Clock():
                robot.t = message.t
            case wire.Pose():
                robot.pose = message
            case wire.Truth():
                robot.truth = message
            case wire.SonarBatch():
                if robot.pose is not None:
                    robot.echoes = echoes(robot.pose, message.ranges, self.robot.sonars)
            case wire.PerceptionModel():
                robot.segments = [_segment(s) for s in message.segments]
            case wire.MissionPlan():
                robot.places = places_of(message)
            case wire.SupervisorEvent():
                self._supervised(robot, message)
            case wire.SimEvent(kind="door", detail=detail) if isinstance(detail.get("door"), str):
                self.moved[detail["door"]] = bool(detail.get("open"))
                if detail["door"] in self.doors:
                    self.doors[detail["door"]] = bool(detail.get("open"))
        if topic in LOGGED:
            self._log(sample)

    def _robot(self, name: str, clock: float | None) -> RobotView:
        """The robot's view; a new one when its `clock` goes back (another run)."""
        robot = self.robots.get(name)
        if robot is None or (clock is not None and clock < robot.t - NEW_RUN):
            if robot is not None:
                self.moved.clear()
            robot = self.robots[name] = RobotView(name)
            self.unbuilt.add(name)
        return robot

    @staticmethod
    def _supervised(robot: RobotView, event: wire.SupervisorEvent) -> None:
        if event.kind == "goal" and event.task is not None:
            goals = robot.goals.setdefault(event.task, {})
            goals[str(event.detail.get("goal"))] = dict(event.detail)
        elif event.kind == "cancelled" and event.task is not None:
            robot.cancelled.add(event.task)
        elif event.kind == "mission-finished":
            robot.finished = True

    def _log(self, sample: Sample) -> None:
        message = sample.message
        if (
            isinstance(message, wire.SupervisorEvent)
            and message.kind == "goal"
            and message.detail.get("status") not in LOGGED_GOALS
        ):
            return
        said = describe(sample)
        if said is None:
            return
        text, style = said
        self.log.append(
            {
                "seq": self.logged,
                "t": sample.t or 0.0,
                "robot": sample.key.robot,
                "node": sample.key.node,
                "text": text,
                "style": style,
            }
        )
        self.logged += 1
        del self.log[:-LOG_KEPT]

    def lines_since(self, seq: int) -> list[dict[str, Any]]:
        """The log's lines numbered `seq` and after (those still kept)."""
        return [line for line in self.log if line["seq"] >= seq]

    def snapshot(self) -> dict[str, Any]:
        """What the page draws now, but the building and the log."""
        return {
            "robots": {name: robot.shown() for name, robot in sorted(self.robots.items())},
            "doors": dict(self.doors),
            "pace": self.pace,
        }


def _segment(segment: wire.ModelSegment) -> dict[str, Any]:
    return {
        "a": list(segment.a),
        "b": list(segment.b),
        "confidence": segment.confidence,
        "explained": segment.explained is not None,
    }
