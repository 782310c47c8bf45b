"""The paper's calibration runs (§4.6-4.7) on one simulated robot: what its wheels truly do
per encoder count, and the odometric error rates that are left (docs/design.md §3.1).

The paper drives a straight metre and a full turn and compares the encoder counts with a
marking pen's trace on the floor. Here both are done many times back to back on an open
floor: a long straight drive, then a long spin on the spot, both at constant wheel orders,
the robot's true pose marked every WINDOW ticks. Each window between two marks gives the
counts (cL, cR) and the true displacement S and rotation dtheta, which §4.7 relates by

    dtheta = (K_r cR - K_l cL) / w,    S = (K_r cR + K_l cL) / 2.

The first is linear in K_r / w and K_l / w (weighted least squares, each window weighted
by the inverse of its wheels' travel); with their ratio K_r / K_l the second gives K_l
from the straight windows. The windows' residuals against the calibrated odometry then
give the filter's rates in its own form (ronde.robot.OdometryNoise), each pair from its
expectation summed over the straight and over the spin:
E[r_S^2] = k_s |dS| + k_pivot |dtheta| and E[r_theta^2] = k_drift |dS| + k_rot |dtheta|, r_S
the displacement residual along the heading on the straight and its whole length on the
spot. After D metres driven and Theta radians turned, K is known to sqrt(k_s / D)
(relative), the drift e / w to sqrt(k_drift / D) rad per m and w to sqrt(k_rot / Theta)
(relative).

What calibration leaves is a bias that grows with the distance: after H metres it adds H / D
of the random slip's variance (and after H_rot radians, H_rot / Theta of the turns'). The
rates written for the filter are the measured ones times (1 + H / D) and (1 + H_rot / Theta):
they cover it up to H metres and H_rot radians between two position fixes, and are that
much too large below. Truth is read here only to measure, as the paper's pen on the floor;
the robot's true wheels only to show what calibration found against them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ronde.calibration import VERSION, Calibration, CalibrationRun, WheelPair
from ronde.places.model import PlaceNetwork
from ronde.robot import OdometryNoise, RobotConfig
from ronde.sim.core import SimConfig, SimCore
from ronde.sim.drive import Wheels

OPEN_FLOOR = PlaceNetwork(name="calibration floor", places={})
SIM = SimConfig(sonars_on=False, beacons_on=False)
TRIAL = 1_000_000  # the calibration's own drive of a robot, apart from runs' trials 0, 1, ...
WINDOW = 1  # ticks between two marks on the floor
STRAIGHT_SPEED = 1.4  # m/s: both wheels' orders on the straight
SPIN_SPEED = 0.9  # m/s: the wheels' opposite orders on the spot, about 3 rad/s
STOP_TICKS = 10  # between the straight and the spin: the motors ramp down in 0.7 s
HORIZON = 30.0  # m between two position fixes that the written rates cover
HORIZON_ROTATION = 2 * math.pi  # rad between two fixes, likewise


@dataclass(frozen=True)
class Estimate:
    """A calibrated value and its standard error."""

    value: float
    error: float


@dataclass(frozen=True)
class Windows:
    """The windows between successive marks of one manoeuvre."""

    left: np.ndarray  # encoder counts over each window
    right: np.ndarray
    distance: np.ndarray  # m: the true displacement along the window's mid heading
    lateral: np.ndarray  # m: and across it
    rotation: np.ndarray  # rad: the true rotation


@dataclass(frozen=True)
class Measurement:
    """What the calibration of one robot found, with the robot's true wheels beside it."""

    seed: int
    K: Estimate  # m per count, the mean of the two wheels'
    imbalance: Estimate  # e = (K_r - K_l) / K
    wheel_base: Estimate  # m
    k_s: Estimate  # m^2 per m: the random slip's, measured
    k_pivot: Estimate  # m^2 per rad
    k_drift: Estimate  # rad^2 per m
    k_rot: Estimate  # rad^2 per rad
    distance: float  # m driven straight
    rotation: float  # rad turned on the spot
    horizon: float  # m
    horizon_rotation: float  # rad
    truth: Wheels  # the robot's true wheels
    true_K: float  # m per count: their mean, as the encoders count it

    def calibration(self) -> Calibration:
        """The calibration file's content: each wheel's K, w, and the rates covering what
        calibration leaves over the horizon."""
        K, e = self.K.value, self.imbalance.value
        cover = 1 + self.horizon / self.distance
        cover_rot = 1 + self.horizon_rotation / self.rotation
        noise = OdometryNoise(
            k_s=self.k_s.value * cover,
            k_pivot=self.k_pivot.value,
            k_drift=self.k_drift.value * cover,
            k_rot=self.k_rot.value * cover_rot,
        )
        measured = CalibrationRun(
            robot=f"sim --seed {self.seed}",
            distance=self.distance,
            rotation=self.rotation,
            horizon=self.horizon,
            horizon_rotation=self.horizon_rotation,
        )
        return Calibration(
            version=VERSION,
            metres_per_count=WheelPair(left=K * (1 - e / 2), right=K * (1 + e / 2)),
            wheel_base=self.wheel_base.value,
            noise=noise,
            measured=measured,
        )


def calibrate(
    robot: RobotConfig,
    seed: int,
    config: SimConfig = SIM,
    distance: float = 600.0,
    turns: float = 20.0,
    horizon: float = HORIZON,
    horizon_rotation: float = HORIZON_ROTATION,
) -> Measurement:
    """Calibrate the simulated robot of `seed`: drive it `distance` metres straight, then
    spin it `turns` full turns on the spot, on its own drive (trial TRIAL) of the robot."""
    if not (distance > 0 and turns > 0 and horizon >= 0 and horizon_rotation >= 0):
        raise ValueError("distance and turns must be positive, the horizons 0 or more")
    core = SimCore(OPEN_FLOOR, robot, (0.0, 0.0, 0.0), seed=seed, config=config, trial=TRIAL)
    tick = config.tick
    straight = _drive(core, (STRAIGHT_SPEED, STRAIGHT_SPEED), distance / STRAIGHT_SPEED / tick)
    _drive(core, (0.0, 0.0), STOP_TICKS)
    spin_rate = 2 * SPIN_SPEED / robot.wheel_base  # rad/s, nominally
    spin = _drive(core, (-SPIN_SPEED, SPIN_SPEED), turns * 2 * math.pi / spin_rate / tick)
    k_left, k_right, w = _geometry(straight, spin)
    dS_straight, dth_straight = _odometry(straight, k_left, k_right, w)
    dS_spin, dth_spin = _odometry(spin, k_left, k_right, w)
    along = (straight.distance - dS_straight) ** 2
    wander = (spin.distance - dS_spin) ** 2 + spin.lateral**2
    drift = (straight.rotation - dth_straight) ** 2
    turn = (spin.rotation - dth_spin) ** 2
    driven, turned = float(np.abs(dS_straight).sum()), float(np.abs(dth_spin).sum())
    # each pair of rates: E[sum r^2] = k sum |dS| + k' sum |dtheta|, on the straight and the spin
    sums = np.array([[driven, np.abs(dth_straight).sum()], [np.abs(dS_spin).sum(), turned]])
    k_s, k_pivot = np.linalg.solve(sums, [along.sum(), wander.sum()]).clip(0.0).tolist()
    k_drift, k_rot = np.linalg.solve(sums, [drift.sum(), turn.sum()]).clip(0.0).tolist()
    K = (k_left + k_right) / 2
    wheels = core.wheels
    return Measurement(
        seed=seed,
        K=Estimate(K, K * math.sqrt(k_s / driven)),
        imbalance=Estimate((k_right - k_left) / K, w * math.sqrt(k_drift / driven)),
        wheel_base=Estimate(w, w * math.sqrt(k_rot / turned)),
        k_s=_rate(k_s, along / np.abs(dS_straight)),
        k_pivot=_rate(k_pivot, wander / np.abs(dth_spin)),
        k_drift=_rate(k_drift, drift / np.abs(dS_straight)),
        k_rot=_rate(k_rot, turn / np.abs(dth_spin)),
        distance=driven,
        rotation=turned,
        horizon=horizon,
        horizon_rotation=horizon_rotation,
        truth=wheels,
        true_K=robot.metres_per_count
        * (wheels.left_radius + wheels.right_radius)
        / (2 * robot.wheel_radius),
    )


def _rate(value: float, per_unit: np.ndarray) -> Estimate:
    """A variance rate with the standard error of the mean of its windows' squared
    residuals per unit travelled (`per_unit`)."""
    return Estimate(value, float(per_unit.std(ddof=1) / math.sqrt(len(per_unit))))


def _drive(core: SimCore, orders: tuple[float, float], ticks: float) -> Windows:
    """Hold the wheel orders for about `ticks` ticks (a whole number of windows), marking
    the true pose and the counts every WINDOW ticks."""
    marks = [(*core.encoders.counts, *core.pose())]
    for _ in range(max(1, round(ticks / WINDOW))):
        for _ in range(WINDOW):
            core.set_motors(*orders)
            core.tick()
        marks.append((*core.encoders.counts, *core.pose()))
    table = np.array(marks, dtype=float)
    left, right, x, y, theta = np.diff(table, axis=0).T
    c, s = np.cos(table[:-1, 4] + theta / 2), np.sin(table[:-1, 4] + theta / 2)
    return Windows(
        left=left, right=right, distance=x * c + y * s, lateral=y * c - x * s, rotation=theta
    )


def _geometry(straight: Windows, spin: Windows) -> tuple[float, float, float]:
    """K_l, K_r (m per count) and w (m) from the windows (§4.7): dtheta = p cR - q cL with
    p = K_r / w, q = K_l / w by weighted least squares over both manoeuvres, then
    S = K_l (p / q cR + cL) / 2 over the straight."""
    left = np.concatenate([straight.left, spin.left])
    right = np.concatenate([straight.right, spin.right])
    rotation = np.concatenate([straight.rotation, spin.rotation])
    root_weight = 1 / np.sqrt(np.abs(left) + np.abs(right))
    design = np.column_stack([right, -left]) * root_weight[:, None]
    (p, q), *_ = np.linalg.lstsq(design, rotation * root_weight, rcond=None)
    ratio = p / q  # K_r / K_l
    k_left = 2 * straight.distance.sum() / (ratio * straight.right + straight.left).sum()
    k_right = ratio * k_left
    return float(k_left), float(k_right), float(k_right / p)


def _odometry(
    windows: Windows, k_left: float, k_right: float, w: float
) -> tuple[np.ndarray, np.ndarray]:
    """(dS, dtheta) of each window as the calibrated translator counts it (§4.7)."""
    left, right = k_left * windows.left, k_right * windows.right
    return (right + left) / 2, (right - left) / w
