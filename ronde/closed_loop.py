"""The sim, vehicle and perception cores and a route follower in one process, a lockstep
tick at a time (no zenoh): what tests and benchmarks drive to measure perception.

Each tick the sim advances, the vehicle integrates its encoders and orders the wheels,
perception takes the estimate; every `report_every`-th tick (as the sim node reports)
perception interprets the sonar ranges since the last report and the latest beacon
sightings, and the corrections it gives are sent to the vehicle as `CorrectPos` text and
answered, as the perception node sends them, before the follower (the supervisor's
FollowRoute behaviour, driving the patrol's points round and round) sees the estimate and
commands the vehicle. Ground truth is recorded for scoring only; nothing here feeds it back.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import msgspec
import numpy as np

from ronde import wire
from ronde.perception.beacons import command
from ronde.perception.corrections import Correction
from ronde.perception.perceiver import Perceiver, Settings
from ronde.places.model import PlaceNetwork, Point
from ronde.robot import OdometryNoise, RobotConfig
from ronde.sim.core import SimConfig, SimCore
from ronde.sim.script import WorldScript
from ronde.supervisor.behaviours import FollowRoute, Observation, Status
from ronde.vehicle.core import VehicleCore
from ronde.vehicle.odometry import wrap

Pose3 = tuple[float, float, float]
DEFAULT_SIM = SimConfig()  # frozen, so safe to share as defaults
DEFAULT_ROBOT = RobotConfig()
DEFAULT_SETTINGS = Settings()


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
    ) -> None:
        """`world` is the building the sim simulates, `map` what perception is told (the
        same by default: pass a copy without beacons, say); `filter_noise` is the vehicle
        filter's odometric model (the robot's by default)."""
        self.sim = SimCore(world, robot, start=start, seed=seed, config=sim)
        if script is not None:
            self.sim.schedule(script)
        self.robot = robot
        self.vehicle = VehicleCore(robot, noise=filter_noise, pose=start)
        self.perceiver = Perceiver(map or world, robot, settings)
        self.record = Record()
        self.follower: FollowRoute | None = None
        self.patrol: list[Point] = []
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
        self.follower = FollowRoute(self.patrol, speed, procedure)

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
        self._send(percepts.corrections)
        self.record.corrections += found + percepts.corrections
        self.record.events += percepts.events

    def _send(self, tested: list[Correction]) -> None:
        for c in tested:
            if not c.accepted or c.pose is None:
                continue
            text, _ = command(c.pose)
            reply = self.vehicle.command(text)
            if not reply.ok:
                self.record.refused += 1
            self.perceiver.on_correction(reply)

    def _follow(self) -> None:
        if self.follower is None:
            return
        if self.follower.status is not Status.running:
            self.follower = FollowRoute(self.patrol, self._speed, self._procedure)
        for text in self.follower.step(Observation.from_pose(self.vehicle.pose)):
            reply = self.vehicle.command(text)
            if not reply.ok:
                raise RuntimeError(f"the vehicle refused {text!r}: {reply.error}")


def without_beacons(network: PlaceNetwork) -> PlaceNetwork:
    """The building as a map without its beacons."""
    return msgspec.structs.replace(network, beacons={})


def rms(values: np.ndarray) -> float:
    return float(math.sqrt(np.mean(np.square(values)))) if len(values) else math.nan
