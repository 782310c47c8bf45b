"""The perception core: position corrections from beacons (§5), unexpected objects from
sonar echoes (§2.4); pure and deterministic.

It keeps the vehicle's recent pose estimates. A beacon batch is compared with the estimate
of its instant and gives the `CorrectPos` commands to send (ronde.perception.beacons); the
vehicle's answer to them is the estimate from then on. Each sonar echo is interpreted from
the latest estimate at or before its instant, carried forward to that instant at the
estimate's own speeds (§4.4); the unexpected ones feed the tracks of obstacles and intruders
(ronde.perception.tracks), whose reports are PerceptionEvents.
"""

from __future__ import annotations

import math

import msgspec
import numpy as np

from ronde import wire
from ronde.perception import beacons, echoes
from ronde.perception.tracks import Tracker
from ronde.places.model import PlaceNetwork
from ronde.robot import RobotConfig

DEFAULT_ROBOT = RobotConfig()  # frozen, so safe to share as a default
HISTORY = 2.0  # s of pose estimates kept for the echoes that come in late
REACH = 2.0  # a range beyond this many times a sensor's maximum range is not a reading
TIME_SLACK = 1e-9  # s


def _finite(*values: float) -> bool:
    return all(map(math.isfinite, values))


def check_pose(pose: wire.Pose) -> None:
    """WireError unless the pose's time, pose and 3x3 covariance are finite numbers."""
    if not _finite(pose.t, pose.x, pose.y, pose.theta, pose.v_s, pose.v_theta):
        raise wire.WireError("Pose: t, x, y, theta, v_s and v_theta must be finite numbers")
    if len(pose.cov) != 3 or any(len(row) != 3 or not _finite(*row) for row in pose.cov):
        raise wire.WireError("Pose.cov: expected a 3x3 matrix of finite numbers")


def check_beacons(batch: wire.BeaconBatch, max_range: float) -> None:
    """WireError unless every sighting has a finite bearing and a range within (0,
    max_range], at a finite time."""
    if not _finite(batch.t):
        raise wire.WireError("BeaconBatch.t: expected a finite number")
    for i, s in enumerate(batch.sightings):
        if not (_finite(s.range, s.bearing) and 0 < s.range <= max_range):
            raise wire.WireError(
                f"BeaconBatch.sightings[{i}]: expected a range within (0, {max_range:g}] m and "
                f"a finite bearing, got {s.range!r}, {s.bearing!r}"
            )


def check_sonar(batch: wire.SonarBatch, sensors: int, max_range: float) -> None:
    """WireError unless every range is None or within [0, max_range], from a sensor the
    robot has, at a finite time."""
    if not _finite(batch.t):
        raise wire.WireError("SonarBatch.t: expected a finite number")
    for i, r in enumerate(batch.ranges):
        if not 0 <= r.sensor < sensors:
            raise wire.WireError(
                f"SonarBatch.ranges[{i}].sensor: {r.sensor}, expected 0..{sensors - 1}"
            )
        if not _finite(r.t) or (r.range is not None and not 0 <= r.range <= max_range):
            raise wire.WireError(
                f"SonarBatch.ranges[{i}]: expected a finite t and a range None or within "
                f"[0, {max_range:g}] m, got {r.t!r}, {r.range!r}"
            )


class PerceptionCore:
    """One robot's perception: fed poses, beacon batches and sonar batches in time order."""

    def __init__(self, network: PlaceNetwork, robot: RobotConfig = DEFAULT_ROBOT) -> None:
        self.network = network
        self.robot = robot
        self.surfaces = echoes.expected_surfaces(network)
        self.tracker = Tracker(robot.sonar_half_angle)
        self.poses: list[wire.Pose] = []

    def check_beacons(self, batch: wire.BeaconBatch) -> None:
        """WireError unless the batch is one this robot's beacon sensor could send."""
        check_beacons(batch, REACH * self.robot.beacon_max_range)

    def check_sonar(self, batch: wire.SonarBatch) -> None:
        """WireError unless the batch is one this robot's sonar ring could send."""
        check_sonar(batch, len(self.robot.sonars), REACH * self.robot.sonar_max_range)

    def on_pose(self, pose: wire.Pose) -> None:
        """The vehicle's estimate at pose.t; one going back in time starts the history anew
        (a vehicle restarted), one at the same instant replaces the last."""
        check_pose(pose)
        if self.poses and pose.t < self.poses[-1].t - TIME_SLACK:
            self.poses.clear()
        if self.poses and pose.t <= self.poses[-1].t + TIME_SLACK:
            self.poses[-1] = pose
        else:
            self.poses.append(pose)
        while len(self.poses) > 1 and self.poses[1].t < pose.t - HISTORY:
            self.poses.pop(0)

    def on_correction(self, reply: wire.Reply) -> None:
        """The vehicle's answer to a CorrectPos: when taken, its corrected estimate replaces
        the latest pose."""
        if not (reply.ok and self.poses) or reply.cov is None:
            return
        if reply.x is None or reply.y is None or reply.theta is None:
            return
        corrected = msgspec.structs.replace(
            self.poses[-1], x=reply.x, y=reply.y, theta=reply.theta, cov=reply.cov
        )
        check_pose(corrected)
        self.poses[-1] = corrected

    def pose_at(self, t: float) -> tuple[tuple[float, float, float], np.ndarray] | None:
        """(X, C) at t: the latest estimate at or before t carried forward at its speeds."""
        before = [p for p in self.poses if p.t <= t + TIME_SLACK]
        if not before:
            return None
        p = before[-1]
        dt = max(t - p.t, 0.0)
        dS, dth = p.v_s * dt, p.v_theta * dt
        mid = p.theta + dth / 2
        X = (p.x + dS * math.cos(mid), p.y + dS * math.sin(mid), p.theta + dth)  # §4.4
        return X, np.array(p.cov)

    def on_beacons(self, batch: wire.BeaconBatch) -> list[str]:
        """The CorrectPos commands for a batch of beacon sightings (§5.3); none when there
        is no estimate of its instant or nothing to correct."""
        self.check_beacons(batch)
        estimate = self.pose_at(batch.t)
        if estimate is None or not beacons.usable(estimate[1]):
            return []
        X, C = estimate
        correction = beacons.correct(
            np.array(X), C, batch.sightings, self.network.beacons, self.robot
        )
        return beacons.commands(correction)

    def on_sonar(self, batch: wire.SonarBatch) -> list[wire.PerceptionEvent]:
        """Interpret a batch of sonar ranges; the reports of tracks due at batch.t."""
        self.check_sonar(batch)
        for r in sorted(batch.ranges, key=lambda r: r.t):
            estimate = self.pose_at(r.t)
            if r.range is None or estimate is None:
                continue
            X, C = estimate
            echo = echoes.interpret(r.t, r.sensor, r.range, X, C, self.surfaces, self.robot)
            if echo.unexpected:
                self.tracker.add(echo)
        return self.tracker.update(batch.t)
