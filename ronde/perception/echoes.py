"""Unexpected sonar echoes: ranges the pre-stored map cannot explain (§2.4, docs/design.md §3.4).

The expected surfaces are the map's walls and the doors the map says are closed. A sonar
hears a surface only specularly (the simulator's rule, sim.sonar): along the perpendicular
from the sensor to the surface's line, when that perpendicular lies within the beam's
half-angle of the sensor's axis and its foot falls on the segment; the range is the
perpendicular distance. From the estimated pose, an echo is predicted for every surface the
beam may see given the pose's uncertainty; an echo is unexpected when it is shorter than
every predicted range by more than a margin (3 sigma of the predicted range plus
ECHO_MARGIN), or when no surface is predicted at all. An unexpected echo is placed on the
beam's axis at its range: a point of something the map does not hold (an obstacle, an
intruder, a door closed that the map says is open).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ronde.places.model import PlaceNetwork, Point
from ronde.robot import RobotConfig, SonarMount

ECHO_MARGIN = 0.3  # m beyond 3 sigma of the predicted range
SIGMAS = 3.0  # how many standard deviations of the pose the predictions allow for

Pose3 = tuple[float, float, float]


@dataclass(frozen=True)
class Surface:
    """A straight piece of expected surface: a wall piece or a door the map says is closed."""

    a: Point
    b: Point


@dataclass(frozen=True)
class Predicted:
    """The specular range to one expected surface and its standard deviation."""

    range: float
    sigma: float


@dataclass(frozen=True)
class Echo:
    """One sonar range interpreted from the estimated pose."""

    t: float
    sensor: int
    range: float
    point: Point  # on the beam's axis at the range, in the building's frame
    origin: Point  # the sensor's estimated position
    axis: float  # the beam axis' direction in the building's frame (rad)
    sigma: float  # m: the point's uncertainty from the pose's, along its longest axis
    predicted: tuple[Predicted, ...]
    unexpected: bool


def expected_surfaces(network: PlaceNetwork) -> list[Surface]:
    """The walls' pieces and the doors the map says are closed."""
    surfaces = [
        Surface(tuple(a), tuple(b)) for wall in network.walls for a, b in itertools.pairwise(wall)
    ]
    surfaces += [Surface(*door.segment) for door in network.doors.values() if not door.open]
    return [s for s in surfaces if s.a != s.b]


def sensor_pose(X: Pose3, mount: SonarMount) -> Pose3:
    """A sensor's pose in the building from the vehicle's pose and the sensor's mounting."""
    x, y, theta = X
    c, s = math.cos(theta), math.sin(theta)
    return x + c * mount.x - s * mount.y, y + s * mount.x + c * mount.y, theta + mount.theta


def sensor_jacobian(X: Pose3, mount: SonarMount) -> np.ndarray:
    """d (x_s, y_s) / d (x, y, theta): 2x3, [[1, 0, j_x], [0, 1, j_y]]."""
    j_x, j_y = sensor_lever(X, mount)
    return np.array([[1.0, 0.0, j_x], [0.0, 1.0, j_y]])


def sensor_lever(X: Pose3, mount: SonarMount) -> tuple[float, float]:
    """d (x_s, y_s) / d theta, the heading column (j_x, j_y) of sensor_jacobian."""
    c, s = math.cos(X[2]), math.sin(X[2])
    return -s * mount.x - c * mount.y, c * mount.x - s * mount.y


def predict(
    X: Pose3,
    C: np.ndarray,
    mount: SonarMount,
    surfaces: Sequence[Surface],
    robot: RobotConfig,
) -> list[Predicted]:
    """The specular ranges the sensor may hear from the expected surfaces, from pose X with
    covariance C: the beam's half-angle widened by SIGMAS sigma of the heading, each segment
    lengthened by SIGMAS sigma of the sensor's position along it."""
    sx, sy, st = sensor_pose(X, mount)
    ax, ay = math.cos(st), math.sin(st)
    J = sensor_jacobian(X, mount)
    C_s = J @ C @ J.T  # the sensor position's covariance
    sigma_theta = math.sqrt(max(float(C[2, 2]), 0.0))
    min_cos = math.cos(min(robot.sonar_half_angle + SIGMAS * sigma_theta, math.pi))
    ranges = []
    for surface in surfaces:
        (x0, y0), (x1, y1) = surface.a, surface.b
        length = math.hypot(x1 - x0, y1 - y0)
        ux, uy = (x1 - x0) / length, (y1 - y0) / length
        d = (sx - x0) * -uy + (sy - y0) * ux  # signed distance to the line, normal (-uy, ux)
        distance = abs(d)
        if distance == 0.0:
            continue
        nx, ny = -uy * d / distance, ux * d / distance  # unit normal, surface -> sensor
        if -(nx * ax + ny * ay) < min_cos:
            continue
        u = np.array([ux, uy])
        slack = SIGMAS * math.sqrt(max(float(u @ C_s @ u), 0.0))
        along = (sx - x0) * ux + (sy - y0) * uy
        if not -slack <= along <= length + slack:
            continue
        h = np.array([nx, ny]) @ J  # d range / d X via the sensor's position (docs/design.md §3.4)
        variance = float(h @ C @ h) + robot.sonar_sigma**2
        ranges.append(Predicted(range=distance, sigma=math.sqrt(max(variance, 0.0))))
    return sorted(ranges, key=lambda p: p.range)


def unexpected(
    measured: float, predicted: Sequence[Predicted], margin: float = ECHO_MARGIN
) -> bool:
    """An echo shorter than every predicted range by more than its margin, or none predicted."""
    return all(measured < p.range - SIGMAS * p.sigma - margin for p in predicted)


def interpret(
    t: float,
    sensor: int,
    measured: float,
    X: Pose3,
    C: np.ndarray,
    surfaces: Sequence[Surface],
    robot: RobotConfig,
    margin: float = ECHO_MARGIN,
) -> Echo:
    """One echo of sensor `sensor` at time t, seen from the estimate (X, C); unexpected by
    more than `margin` beyond 3 sigma."""
    mount = robot.sonars[sensor]
    sx, sy, st = sensor_pose(X, mount)
    predicted = tuple(predict(X, C, mount, surfaces, robot))
    ax, ay = math.cos(st), math.sin(st)
    J = sensor_jacobian(X, mount)
    J[:, 2] += measured * np.array([-ay, ax])  # the point = sensor + range * axis(theta)
    sigma = math.sqrt(max(float(np.linalg.eigvalsh(J @ C @ J.T)[-1]), 0.0))
    return Echo(
        t=t,
        sensor=sensor,
        range=measured,
        point=(sx + measured * ax, sy + measured * ay),
        origin=(sx, sy),
        axis=st,
        sigma=sigma,
        predicted=predicted,
        unexpected=unexpected(measured, predicted, margin),
    )
