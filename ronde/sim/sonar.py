"""The sonar ring: a specular echo model over obstacle segments and circles, fired one
sensor at a time.

A sonar hears a wall only along the wall's normal (specular reflection; sonars, paper §2.4):
the echo comes back when the perpendicular from the sensor to the segment's line falls on
the segment, lies within the beam's half-angle of the sensor's axis and is not occluded.
The range is that perpendicular distance. A circle (an intruder) has a normal facing the
sensor wherever it is: it echoes whenever its centre lies within the half-angle, at the
distance to its near side. The nearest echo not occluded is heard.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Sequence

import numpy as np

from ronde.places.model import Point
from ronde.robot import RobotConfig, SonarMount
from ronde.sim.world import Circle, LineOfSight, Pose, Segment
from ronde.wire import SonarRange


def sensor_pose(body: Pose, mount: SonarMount) -> Pose:
    """A sensor's world pose from the body's pose and the sensor's mounting in the body."""
    x, y, theta = body
    c, s = math.cos(theta), math.sin(theta)
    return x + c * mount.x - s * mount.y, y + s * mount.x + c * mount.y, theta + mount.theta


def specular_echo(
    sensor: Pose,
    segments: Sequence[Segment],
    half_angle: float,
    max_range: float,
    clear: LineOfSight,
    circles: Sequence[Circle] = (),
) -> tuple[float, str] | None:
    """The nearest specular echo within max_range: its range and what returned it."""
    sx, sy, st = sensor
    ax, ay = math.cos(st), math.sin(st)
    min_cos = math.cos(half_angle)
    echoes: list[tuple[float, Point, str]] = []  # range, where it was returned, by what
    for seg in segments:
        x0, y0, ux, uy, length = seg.frame
        d = (sx - x0) * -uy + (sy - y0) * ux  # signed distance to the line, normal (-uy, ux)
        distance = abs(d)
        if distance == 0.0 or distance > max_range:
            continue
        towards_x, towards_y = uy * d / distance, -ux * d / distance  # sensor -> foot, unit
        if towards_x * ax + towards_y * ay < min_cos:
            continue
        along = (sx - x0) * ux + (sy - y0) * uy
        if not 0.0 <= along <= length:
            continue
        echoes.append((distance, (x0 + ux * along, y0 + uy * along), seg.label))
    for circle in circles:
        (cx, cy), radius = circle.centre, circle.radius
        centre = math.hypot(cx - sx, cy - sy)
        distance = centre - radius
        if distance <= 0.0 or distance > max_range:
            continue
        towards_x, towards_y = (cx - sx) / centre, (cy - sy) / centre
        if towards_x * ax + towards_y * ay < min_cos:
            continue
        foot = (sx + towards_x * distance, sy + towards_y * distance)
        echoes.append((distance, foot, circle.label))
    for distance, foot, label in sorted(echoes):
        if clear((sx, sy), foot):
            return distance, label
    return None


def specular_range(
    sensor: Pose,
    segments: Sequence[Segment],
    half_angle: float,
    max_range: float,
    clear: LineOfSight,
    circles: Sequence[Circle] = (),
) -> float | None:
    """The nearest specular echo's range within max_range, or None."""
    echo = specular_echo(sensor, segments, half_angle, max_range, clear, circles)
    return None if echo is None else echo[0]


class SonarRing:
    """The ring of sonars, fired in turn 0, 1, ..., n-1, 0, ... with noise and dropouts."""

    def __init__(self, robot: RobotConfig, rng: np.random.Generator) -> None:
        self.robot = robot
        self.rng = rng
        self.next_sensor = 0
        self.heard: str | None = None  # the label of what returned the last echo (truth)

    def fire(
        self,
        t: float,
        body: Pose,
        segments: Sequence[Segment],
        clear: LineOfSight,
        circles: Sequence[Circle] = (),
        deaf: Collection[int] = (),
    ) -> SonarRange:
        """Fire the next sensor at sim time t from the body pose; every firing draws the same.
        A sensor in `deaf` (a dropout of the world script) hears nothing."""
        robot = self.robot
        sensor = self.next_sensor
        self.next_sensor = (sensor + 1) % len(robot.sonars)
        dropout, z = self.rng.random(), self.rng.standard_normal()
        pose = sensor_pose(body, robot.sonars[sensor])
        echo = specular_echo(
            pose, segments, robot.sonar_half_angle, robot.sonar_max_range, clear, circles
        )
        self.heard = None
        if echo is None or dropout < robot.sonar_dropout or sensor in deaf:
            return SonarRange(t=t, sensor=sensor, range=None)
        true, self.heard = echo
        return SonarRange(t=t, sensor=sensor, range=max(0.0, true + robot.sonar_sigma * z))
