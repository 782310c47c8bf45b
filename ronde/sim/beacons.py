"""The beacon sensor: range and bearing to every beacon in range and in sight (paper §5.3).

Bearings are relative to the robot's heading, wrapped to [-pi, pi) as in docs/design.md §3.
"""

from __future__ import annotations

import math

import numpy as np

from ronde.angles import wrap
from ronde.places.model import Beacon
from ronde.robot import RobotConfig
from ronde.sim.world import LineOfSight, Pose
from ronde.wire import BeaconBatch, BeaconSighting


def sight(
    pose: Pose, beacon: Beacon, max_range: float, clear: LineOfSight
) -> tuple[float, float] | None:
    """True (range, bearing) from the robot to a beacon, or None when out of range or hidden."""
    x, y, theta = pose
    dx, dy = beacon.x - x, beacon.y - y
    distance = math.hypot(dx, dy)
    if distance > max_range or not clear((x, y), (beacon.x, beacon.y)):
        return None
    return distance, wrap(math.atan2(dy, dx) - theta)  # D* = D, a* = atan2(dy, dx) - theta


class BeaconSensor:
    """Sights the building's beacons with Gaussian range and bearing noise."""

    def __init__(
        self, robot: RobotConfig, beacons: dict[str, Beacon], rng: np.random.Generator
    ) -> None:
        self.robot = robot
        self.beacons = beacons
        self.rng = rng

    def read(self, t: float, pose: Pose, clear: LineOfSight) -> BeaconBatch:
        """Every beacon seen from the pose at sim time t; each beacon draws the same each time."""
        robot = self.robot
        sightings = []
        draws = self.rng.standard_normal((len(self.beacons), 2)).tolist()  # in one call
        for (name, beacon), (z_range, z_bearing) in zip(self.beacons.items(), draws, strict=True):
            seen = sight(pose, beacon, robot.beacon_max_range, clear)
            if seen is None:
                continue
            distance, bearing = seen
            sightings.append(
                BeaconSighting(
                    beacon=name,
                    range=distance + robot.beacon_sigma_range * z_range,
                    bearing=wrap(bearing + robot.beacon_sigma_bearing * z_bearing),
                )
            )
        return BeaconBatch(t=t, sightings=sightings)
