"""The paper's calibration runs (§4.5, §4.7), done in the simulator.

Drive a straight metre and a full turn, many times with different seeds, and compare what
the encoders counted with what the robot truly did: K (metres per count) from the metre,
the effective wheel base from the turn, the heading drift per metre that an imbalance in
the wheel radii causes, and the odometric error rates K_drift, K_rot (and k_s) from the
spread of the errors. The sim and the vehicle controller run as cores in
one process; truth is read here only to measure, as the paper's marking pen on the floor.
"""

from __future__ import annotations

import math
import statistics
from dataclasses import dataclass

from ronde.places.model import PlaceNetwork
from ronde.robot import RobotConfig
from ronde.sim.core import SimConfig, SimCore
from ronde.vehicle import protocol
from ronde.vehicle.core import VehicleCore

OPEN_FLOOR = PlaceNetwork(name="calibration floor", places={"start": {"x": 0.0, "y": 0.0}})


@dataclass(frozen=True)
class Estimate:
    """A calibrated value with its standard error over the runs."""

    value: float
    error: float


@dataclass(frozen=True)
class Calibration:
    runs: int
    K: Estimate  # m per count
    wheel_base: Estimate  # m
    drift: Estimate  # rad per m: the mean heading error of a straight metre (wheel imbalance)
    k_s: Estimate  # m^2 per m
    k_drift: Estimate  # rad^2 per m
    k_rot: Estimate  # rad^2 per rad


@dataclass(frozen=True)
class _Run:
    left: int  # encoder counts over the run
    right: int
    true_distance: float
    true_rotation: float  # unwrapped


def _drive(robot: RobotConfig, sim: SimConfig, seed: int, command: str) -> _Run:
    core = SimCore(OPEN_FLOOR, robot, start=(0.0, 0.0, 0.0), seed=seed, config=sim)
    vehicle = VehicleCore(robot)
    out = core.tick()
    first = out.encoders
    vehicle.step(first)
    vehicle.command(command)
    settled = 0
    while settled < 3:
        out = core.tick()
        motors, pose = vehicle.step(out.encoders)
        core.set_motors(motors.left, motors.right)
        busy = pose.move_state != "HOLD" or pose.turn_state != "HOLD"
        settled = 0 if busy or abs(pose.v_s) > 1e-3 or abs(pose.v_theta) > 1e-3 else settled + 1
    x, y, theta = core.pose()
    return _Run(
        out.encoders.left - first.left, out.encoders.right - first.right, math.hypot(x, y), theta
    )


def _estimate(samples: list[float]) -> Estimate:
    return Estimate(statistics.fmean(samples), statistics.stdev(samples) / math.sqrt(len(samples)))


def _variance(samples: list[float], per: float) -> Estimate:
    """Variance per unit travelled, with the standard error of a sample variance."""
    n = len(samples)
    variance = statistics.variance(samples) / per
    return Estimate(variance, variance * math.sqrt(2 / (n - 1)))


def calibrate(robot: RobotConfig, sim: SimConfig, runs: int = 100) -> Calibration:
    """Run the straight metre and the full turn `runs` times each (seeds 0..runs-1)."""
    move, turn = protocol.MOVE_DEFAULTS, protocol.TURN_DEFAULTS
    metre = protocol.move(1.0, move.speed, move.accel)
    full_turn = protocol.turn(360.0, turn.speed, turn.accel)
    metres = [_drive(robot, sim, seed, metre) for seed in range(runs)]
    turns = [_drive(robot, sim, seed, full_turn) for seed in range(runs)]
    K = _estimate([r.true_distance / ((r.left + r.right) / 2) for r in metres])  # §4.7
    wheel_base = _estimate([K.value * (r.right - r.left) / r.true_rotation for r in turns])

    def distance_error(r: _Run) -> float:  # dS = K (dCr + dCl) / 2
        return r.true_distance - K.value * (r.left + r.right) / 2

    def rotation_error(r: _Run) -> float:  # dtheta = K (dCr - dCl) / w
        return r.true_rotation - K.value * (r.right - r.left) / wheel_base.value

    return Calibration(
        runs=runs,
        K=K,
        wheel_base=wheel_base,
        drift=_estimate([rotation_error(r) for r in metres]),
        k_s=_variance([distance_error(r) for r in metres], 1.0),
        k_drift=_variance([rotation_error(r) for r in metres], 1.0),
        k_rot=_variance([rotation_error(r) for r in turns], 2 * math.pi),
    )
