"""Whether a run's robots kept to their own namespaces: every message the recording holds
under `ronde/<robot>/` came from that robot's own nodes and is about that robot's own
world.

Each robot's world is its own (ronde.sim.node), so a message crossing namespaces shows as a
break in what one robot's keys say: its truth starts at its own start place and moves at
most a wheel's reach a tick; its vehicle's estimate stays near that truth once the vehicle
has been told where it starts; the sim's batches and the members' answers on a key carry
that member's name and rising ticks; its plan starts at its start place. Pure: it is given
the recording's messages.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field

import msgspec

from ronde import wire

START_TOLERANCE = 0.05  # m: the first truth from the start place (the sim puts it there)
MAX_STEP = 0.2  # m a tick: above any wheel speed (1 m/s) times the tick (80 ms), twice over
MAX_ESTIMATE_ERROR = 1.5  # m: the estimate from the truth of the same instant


@dataclass
class _Robot:
    start: tuple[float, float]
    start_place: str
    truth: dict[float, tuple[float, float]] = field(default_factory=dict)
    last: tuple[float, float, float] | None = None  # t, x, y of its latest truth
    ticks: dict[str, int] = field(default_factory=dict)  # key -> last tick seen


def check(
    messages: Iterable[tuple[str, bytes]], starts: dict[str, tuple[str, tuple[float, float]]]
) -> tuple[int, list[str]]:
    """The messages checked and what is wrong with them, given each robot's start place
    and its position (robot -> (place, (x, y)))."""
    robots = {name: _Robot(xy, place) for name, (place, xy) in starts.items()}
    problems: list[str] = []
    poses: list[tuple[str, wire.Pose]] = []
    checked = 0
    for key, payload in messages:
        checked += 1
        parts = key.split("/")
        robot = robots.get(parts[1]) if len(parts) >= 3 and parts[0] == wire.ROOT else None
        if robot is None:
            problems.append(f"{key}: not under the namespace of a robot of the run")
            continue
        topic = "/".join(parts[2:])
        try:
            problem = _checked(robot, key, topic, payload, poses)
        except msgspec.DecodeError as exc:
            problem = f"{key}: {exc}"
        if problem is not None:
            problems.append(problem)
    for key, pose in poses:
        problem = _estimate(robots[key.split("/")[1]], key, pose)
        if problem is not None:
            problems.append(problem)
    return checked, problems


def _checked(
    robot: _Robot, key: str, topic: str, payload: bytes, poses: list[tuple[str, wire.Pose]]
) -> str | None:
    if topic == "sim/truth":
        return _truth(robot, key, wire.decode(payload, wire.Truth))
    if topic == "vehicle/pose":
        pose = wire.decode(payload, wire.Pose)
        if pose.t > 0.0:  # at t = 0 the vehicle has yet to be told where it was put
            poses.append((key, pose))
        return None
    if topic.startswith("sim/batch/"):
        return _tick(robot, key, wire.decode(payload, wire.Batch).tick)
    if topic.startswith("sim/ack/"):
        ack = wire.decode(payload, wire.Ack)
        if ack.node != topic.removeprefix("sim/ack/"):
            return f"{key}: an answer from {ack.node!r}"
        return _tick(robot, key, ack.tick)
    if topic == "sim/clock":
        return _tick(robot, key, wire.decode(payload, wire.Clock).tick)
    if topic == "supervisor/plan":
        plan = wire.decode(payload, wire.MissionPlan)
        if plan.start_place != robot.start_place:
            return f"{key}: a plan from {plan.start_place}, the robot is at {robot.start_place}"
    return None


def _truth(robot: _Robot, key: str, truth: wire.Truth) -> str | None:
    robot.truth[truth.t] = (truth.x, truth.y)
    last, robot.last = robot.last, (truth.t, truth.x, truth.y)
    if last is None:
        off = math.dist(robot.start, (truth.x, truth.y))
        if off > START_TOLERANCE:
            return f"{key}: the first truth ({truth.x:.2f}, {truth.y:.2f}) is {off:.2f} m off"
        return None
    step = math.dist(last[1:], (truth.x, truth.y))
    if truth.t <= last[0] or step > MAX_STEP:
        return (
            f"{key}: t = {truth.t:.2f} at ({truth.x:.2f}, {truth.y:.2f}) after t = {last[0]:.2f} "
            f"at ({last[1]:.2f}, {last[2]:.2f}): not the same robot's next tick"
        )
    return None


def _tick(robot: _Robot, key: str, tick: int) -> str | None:
    last = robot.ticks.get(key, -1)
    robot.ticks[key] = tick
    if tick <= last:
        return f"{key}: tick {tick} after tick {last}"
    return None


def _estimate(robot: _Robot, key: str, pose: wire.Pose) -> str | None:
    truth = robot.truth.get(pose.t)
    if truth is None:
        return f"{key}: an estimate at t = {pose.t:.2f}, when the robot's sim has no truth"
    off = math.dist(truth, (pose.x, pose.y))
    if off > MAX_ESTIMATE_ERROR:
        return f"{key}: the estimate at t = {pose.t:.2f} is {off:.2f} m from the robot's truth"
    return None
