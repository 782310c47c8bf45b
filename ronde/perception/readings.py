"""Sonar readings placed in the building's frame from the pose estimate of their own instant
(§2.4, §3.2 principle 2).

A reading of range r from a sensor at s facing `axis` says, by the specular rule the sonars
follow (ronde.sim.sonar), that a surface is tangent to the circle of radius r about s with
its normal within the beam's half-angle of the axis: it is not a point on the axis (the
foot of the perpendicular may be up to r tan(half-angle) off it).

A reading is placed from the pose window's estimate at or before its instant, moved on by
the odometric step to the firing (ronde.perception.window). That estimate improves as later
observations condition the window, so a reading kept for later use is placed again from the
window's current figures (`again`) before it is used: its step from the estimate is fixed,
its position follows the estimate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ronde.perception.echoes import sensor_lever, sensor_pose
from ronde.perception.window import PoseWindow, moved
from ronde.robot import RobotConfig


@dataclass(frozen=True, eq=False)
class Reading:
    """One range, placed: the sensor's estimated position and axis at the firing."""

    t: float
    sensor: int
    range: float
    s: np.ndarray  # the sensor's position (2)
    axis: float  # the beam's axis (rad, building frame)
    index: int  # the window estimate it was placed from
    Js: np.ndarray  # d s / d X_index (2 x 3)
    dS: float  # the odometric step from that estimate to the firing
    dth: float

    def foot(self, n: np.ndarray) -> np.ndarray:
        """Where it meets a surface of normal n (pointing away from the sensor)."""
        return self.s + self.range * n


def _placed(
    X_index: np.ndarray,
    t: float,
    sensor: int,
    range_: float,
    index: int,
    dS: float,
    dth: float,
    robot: RobotConfig,
) -> Reading:
    mount = robot.sonars[sensor]
    start = tuple(X_index.tolist())
    X = moved(start, dS, dth)
    sx, sy, axis = sensor_pose(X, mount)
    # d s / d X_index = (d s / d X)(d X / d X_index): the sensor's [[1, 0, j_x], [0, 1, j_y]]
    # (echoes.sensor_jacobian) times the step's [[1, 0, -dS sin theta], [0, 1, dS cos theta],
    # [0, 0, 1]] (window.step_jacobian) is [[1, 0, j_x - dS sin theta], [0, 1, j_y + dS cos
    # theta]], every other product exact
    j_x, j_y = sensor_lever(X, mount)
    heading = start[2]
    Js = np.array(
        [[1.0, 0.0, -dS * math.sin(heading) + j_x], [0.0, 1.0, dS * math.cos(heading) + j_y]]
    )
    return Reading(
        t, sensor, range_, np.array([sx, sy]), math.remainder(axis, 2 * math.pi), index, Js, dS, dth
    )


def place(
    window: PoseWindow, t: float, sensor: int, range_: float, robot: RobotConfig
) -> Reading | None:
    """A range of `sensor` fired at t, placed from the window's pose at t; None when the
    window holds no pose that early."""
    instant = window.instant(t)
    if instant is None:
        return None
    X_index = window.estimate(instant.index)
    return _placed(X_index, t, sensor, range_, instant.index, instant.dS, instant.dth, robot)


def again(reading: Reading, window: PoseWindow, robot: RobotConfig) -> Reading:
    """The reading placed from the window's current figures for its estimate."""
    return _placed(
        window.estimate(reading.index),
        reading.t,
        reading.sensor,
        reading.range,
        reading.index,
        reading.dS,
        reading.dth,
        robot,
    )
