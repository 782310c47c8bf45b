"""The sim, vehicle and perception cores and a route follower in one process, a lockstep
tick at a time (no zenoh): what tests and benchmarks drive to measure perception.

Each tick the sim advances, the vehicle integrates its encoders and orders the wheels,
perception takes the estimate; every `report_every`-th tick (as the sim node reports)
perception interprets the sonar ranges since the last report and the latest beacon
sightings, and the corrections it gives are sent to the vehicle as `CorrectPos` text and
answered, as the perception node sends them, before the follower (the supervisor's
FollowRoute behaviour, driving the patrol's points one leg at a time, round and round)
sees the estimate and commands the vehicle. With a guard, the loop stops the robot and the
patrol once perception reports the route ahead blocked or a door on it closed, as the rule
base will on those percepts, or once the free distance ahead to an obstacle is less than
the body's front and STOP_MARGIN, as the behaviours will. Ground truth is recorded for
scoring only; nothing here feeds it back.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import msgspec
import numpy as np

from ronde import wire
from ronde.angles import wrap
from ronde.calibration import Calibration
from ronde.perception import detection
from ronde.perception.corrections import Correction
from ronde.perception.perceiver import Perceiver, Settings
from ronde.places.model import PlaceNetwork, Point
from ronde.robot import OdometryNoise, RobotConfig
from ronde.sim.core import SimConfig, SimCore
from ronde.sim.script import WorldScript
from ronde.supervisor.behaviours import FollowRoute, MotionOptions, Observation, Status
from ronde.vehicle import protocol
from ronde.vehicle.core import VehicleCore

Pose3 = tuple[float, float, float]
DEFAULT_SIM = SimConfig()  # frozen, so safe to share as defaults
DEFAULT_ROBOT = RobotConfig()
DEFAULT_SETTINGS = Settings()
GUARD_MARGIN = 0.1  # m each side of the body that a blocking segment is looked for
STOP_MARGIN = 0.9  # m between the body's front and an obstacle that stops it: braking from
# 0.5 m/s at 0.3 m/s^2 (0.42 m), a report's latency (0.12 m), and room to spare


@dataclass
class Record:
    """What a run went through, tick by tick."""

    t: list[float] = field(default_factory=list)
    truth: list[Pose3] = field(default_factory=list)
    estimate: list[Pose3] = field(default_factory=list)
    cov: list[np.ndarray] = field(default_factory=list)
    corrections: list[Correction] = field(default_factory=list)
    events: list[wire.PerceptionEvent] = field(default_factory=list)
    world: list[wire.SimEvent] = field(default_factory=list)
    refused: int = 0  # corrections the vehicle refused

    def errors(self) -> np.ndarray:
        """truth - estimate per tick, heading wrapped: n x 3."""
        e = np.array(self.truth) - np.array(self.estimate)
        e[:, 2] = [wrap(v) for v in e[:, 2]]
        return e

    def nees(self, after: float = 1.0) -> np.ndarray:
        """e^T C^-1 e at every tick from sim time `after` (C is singular at the start)."""
        e = self.errors()
        return np.array(
            [
                float(v @ np.linalg.solve(C, v))
                for t, v, C in zip(self.t, e, self.cov, strict=True)
                if t >= after
            ]
        )

    @property
    def contacts(self) -> list[wire.SimEvent]:
        return [e for e in self.world if e.kind == "collision"]


class ClosedLoop:
    """One robot in a building, perceiving, driven round a patrol."""

    def __init__(
        self,
        world: PlaceNetwork,
        start: Pose3,
        seed: int = 0,
        sim: SimConfig = DEFAULT_SIM,
        robot: RobotConfig = DEFAULT_ROBOT,
        map: PlaceNetwork | None = None,
        settings: Settings = DEFAULT_SETTINGS,
        filter_noise: OdometryNoise | None = None,
        script: WorldScript | None = None,
        guard: float | None = None,
        calibration: Calibration | None = None,
    ) -> None:
        """`world` is the building the sim simulates, `map` what perception is told (the
        same by default: pass a copy without beacons, say); `filter_noise` is the vehicle
        filter's odometric model (the robot's, or the calibration's, by default); `calibration`,
        the vehicle's (ronde.calibration); `guard`, how far ahead along the
        route a blocking percept stops the patrol (None: never)."""
        self.sim = SimCore(world, robot, start=start, seed=seed, config=sim)
        if script is not None:
            self.sim.schedule(script)
        self.robot = robot
        self.vehicle = VehicleCore(robot, noise=filter_noise, pose=start, calibration=calibration)
        self.perceiver = Perceiver(map or world, robot, settings)
        self.record = Record()
        self.follower: FollowRoute | None = None
        self.patrol: list[Point] = []
        self.guard = guard
        self.stopped: wire.PerceptionEvent | None = None  # what stopped the patrol
        self._next = 0  # the patrol point the follower drives to
        self._ranges: list[wire.SonarRange] = []
        self._beacons: wire.BeaconBatch | None = None
        out = self.sim.tick()
        self.vehicle.step(out.encoders)

    def drive(
        self, points: Sequence[Point], speed: float = 0.5, procedure: str = "straight"
    ) -> None:
        """Follow these points round and round from now on."""
        self.patrol = list(points)
        self._speed, self._procedure = speed, procedure
        self._next = 0
        self.follower = FollowRoute([self.patrol[0]], MotionOptions(speed=speed), procedure)

    def run(self, until: float) -> Record:
        """Tick until sim time `until`."""
        while self.sim.t < until - 1e-9:
            self.tick()
        return self.record

    def tick(self) -> None:
        out = self.sim.tick()
        motors, pose = self.vehicle.step(out.encoders)
        self.sim.set_motors(motors.left, motors.right)
        self.perceiver.on_pose(pose)
        self._ranges += out.sonar.ranges
        if out.beacons is not None:
            self._beacons = out.beacons
        if out.clock.tick % self.robot.report_every == 0:
            self._report(out.clock.t)
        self._follow()
        now = self.vehicle.pose
        record = self.record
        record.t.append(out.clock.t)
        record.truth.append((out.truth.x, out.truth.y, out.truth.theta))
        record.estimate.append((now.x, now.y, now.theta))
        record.cov.append(np.array(now.cov))
        record.world += out.events

    def _report(self, t: float) -> None:
        found: list[Correction] = []
        if self._beacons is not None:
            found += self.perceiver.on_beacons(self._beacons)
            self._send(found)
            self._beacons = None
        percepts = self.perceiver.on_sonar(wire.SonarBatch(t=t, ranges=self._ranges))
        self._ranges = []
        if percepts.reset is not None:  # relocalized after a kidnap, as the node does
            reset = protocol.reset_pos(percepts.reset.pose, percepts.reset.covariance.tolist())
            self.perceiver.on_correction(self.vehicle.command(reset))
        else:
            self._send(percepts.corrections)
        self.record.corrections += found + percepts.corrections
        self.record.events += percepts.events
        if self.guard is not None and self.follower is not None:
            self._watch(percepts.events)

    def ahead(self) -> list[Point]:
        """The route from the estimate through the patrol points still to come."""
        now = self.vehicle.pose
        rest = self.patrol[self._next :] + self.patrol[: self._next]
        return [(now.x, now.y), *rest]

    def _watch(self, events: list[wire.PerceptionEvent]) -> None:
        """Stop the patrol on a blocked route or a closed door across the route ahead."""
        assert self.guard is not None
        path = self.ahead()
        width = self.robot.width + 2 * GUARD_MARGIN
        blocked = self.perceiver.route_blocked(path, width, self.guard)
        doors = [e for e in events if e.kind == "door-closed" and self._across(e, path)]
        found = blocked or (doors[0] if doors else None)
        now = self.vehicle.pose
        front = self.robot.length - self.robot.rear_overhang
        free = self.perceiver.free_distance((now.x, now.y, now.theta), width, self.guard, True)
        if found is None and free.distance < front + STOP_MARGIN:
            detail = {"segment": free.blocked_by, "free": free.distance}
            found = wire.PerceptionEvent(
                t=now.t, kind="free-distance", x=now.x, y=now.y, detail=detail
            )
        if found is not None:
            self.stopped = found
            self.follower = None
            reply = self.vehicle.command("stop")
            assert reply.ok

    def _across(self, event: wire.PerceptionEvent, path: list[Point]) -> bool:
        door = self.perceiver.network.doors[event.detail["door"]]
        (ax, ay), (bx, by) = door.segment
        travelled = 0.0
        for p, q in itertools.pairwise(path):
            if detection.crosses(p, q, (ax, ay), (bx, by)):
                return True
            travelled += math.dist(p, q)
            if travelled > (self.guard or 0.0):
                break
        return False

    def _send(self, tested: list[Correction]) -> None:
        for c in tested:
            if not c.accepted or c.pose is None:
                continue
            reply = self.vehicle.command(protocol.correct_pos(c.pose.Y.tolist(), c.pose.K.tolist()))
            if not reply.ok:
                self.record.refused += 1
            self.perceiver.on_correction(reply)

    def _follow(self) -> None:
        if self.follower is None:
            return
        if self.follower.status is not Status.running:
            self._next = (self._next + 1) % len(self.patrol)
            self.follower = FollowRoute(
                [self.patrol[self._next]], MotionOptions(speed=self._speed), self._procedure
            )
        for text in self.follower.step(Observation.from_pose(self.vehicle.pose)):
            reply = self.vehicle.command(text)
            if not reply.ok:
                raise RuntimeError(f"the vehicle refused {text!r}: {reply.error}")


def without_beacons(network: PlaceNetwork) -> PlaceNetwork:
    """The building as a map without its beacons."""
    return msgspec.structs.replace(network, beacons={})


def rms(values: np.ndarray) -> float:
    return float(math.sqrt(np.mean(np.square(values)))) if len(values) else math.nan
