"""Scenes for the perception tests: a pose window filled by a drive, and the sonar readings
a wall gives along it by the simulator's specular rule."""

from __future__ import annotations

import math

import numpy as np

from ronde import wire
from ronde.perception.readings import Reading, place
from ronde.perception.window import PoseWindow, step
from ronde.robot import RobotConfig
from ronde.sim.sonar import sensor_pose, specular_range
from ronde.sim.world import Segment
from ronde.vehicle.odometry import predict_covariance

ROBOT = RobotConfig()
CYCLE = 0.08


def drive(
    n: int = 40,
    dS: float = 0.04,
    dth: float = 0.0008,
    C0: np.ndarray | None = None,
    X0: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> list[wire.Pose]:
    """The vehicle's estimates of n cycles of a steady drive, covariance grown as the
    vehicle grows it (§4.5)."""
    X = np.array(X0, dtype=float)
    C = np.diag([1e-4, 1e-4, 3e-5]) if C0 is None else C0
    poses = []
    for i in range(n):
        speeds = (dS / CYCLE, dth / CYCLE) if i else (0.0, 0.0)
        poses.append(
            wire.Pose(
                t=i * CYCLE,
                x=float(X[0]),
                y=float(X[1]),
                theta=float(X[2]),
                cov=np.asarray(C).tolist(),
                v_s=speeds[0],
                v_theta=speeds[1],
                move_state="MOVE",
                turn_state="HOLD",
            )
        )
        C = np.array(predict_covariance(C, X[2], dS, dth, ROBOT.noise))
        X = step(X, dS, dth)
    return poses


def window_of(poses: list[wire.Pose], span: float = 100.0) -> PoseWindow:
    window = PoseWindow(span)
    for pose in poses:
        window.add(pose)
    return window


def wall(tilt_deg: float, y: float = 2.0) -> Segment:
    """A wall north of the drive, its direction `tilt_deg` from the x axis."""
    slope = math.tan(math.radians(tilt_deg))
    return Segment((-5.0, y - 5.0 * slope), (10.0, y + 10.0 * slope), "wall")


def firings(window: PoseWindow, surface: Segment, until: float) -> list[tuple[float, int, float]]:
    """(t, sensor, true range) of every firing, one sensor every 60 ms in turn, that hears
    the surface from the window's poses taken as the truth."""
    heard = []
    for k in range(int(until / ROBOT.sonar_period)):
        t, sensor = ROBOT.sonar_period * k, k % len(ROBOT.sonars)
        instant = window.instant(t)
        X = step(window.estimate(instant.index), instant.dS, instant.dth)
        pose = sensor_pose(tuple(X), ROBOT.sonars[sensor])
        r = specular_range(pose, [surface], ROBOT.sonar_half_angle, 5.0, lambda a, b: True)
        if r is not None:
            heard.append((t, sensor, r))
    return heard


def readings(
    window: PoseWindow, heard: list[tuple[float, int, float]], noise: np.ndarray
) -> list[Reading]:
    found = [
        place(window, t, sensor, r + e, ROBOT)
        for (t, sensor, r), e in zip(heard, noise, strict=True)
    ]
    assert all(r is not None for r in found)
    return found  # type: ignore[return-value]
