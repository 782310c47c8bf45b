"""`ronde calibrate`: the paper's calibration runs find each simulated robot's own wheels.

Robots 0..9 (the `calibrations` fixture, ronde.calibrate's own code) against the truth the
simulation drew for them: every estimate within 4 standard errors of it, and the standard
errors honest, the sum of squared standardized errors over the 10 robots below its chi-square
99.9 % quantile (a calibration whose errors are what it says fails that 1 time in 1000).
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from scipy.stats import chi2

from ronde.calibrate import OPEN_FLOOR, SIM, Estimate, Measurement
from ronde.calibration import Calibration, load_calibration
from ronde.robot import RobotConfig
from ronde.sim.core import SimConfig, SimCore
from ronde.sim.drive import filter_form
from ronde.vehicle.core import VehicleCore

from helpers import CALIBRATED, run_ronde

TOP = chi2.ppf(0.999, len(CALIBRATED))
pytestmark = pytest.mark.timeout(600)  # the calibrations take about 10 s alone


def standardized(pairs: list[tuple[Estimate, float]]) -> list[float]:
    return [(estimate.value - truth) / estimate.error for estimate, truth in pairs]


def check(pairs: list[tuple[Estimate, float]]) -> None:
    z = standardized(pairs)
    assert all(abs(value) < 4 for value in z), z
    assert sum(value * value for value in z) < TOP, z


def test_k_and_wheel_base_are_found(calibrations: dict[int, Measurement]) -> None:
    found = calibrations.values()
    check([(m.K, m.true_K) for m in found])
    check([(m.wheel_base, m.truth.wheel_base) for m in found])
    for m in found:  # a wheel-base error of up to 1.5 %, found to a few parts in 10 000
        assert m.wheel_base.error < 5e-4 * m.wheel_base.value


def test_the_wheel_imbalance_is_found_with_its_sign(calibrations: dict[int, Measurement]) -> None:
    check([(m.imbalance, m.truth.imbalance) for m in calibrations.values()])
    for m in calibrations.values():  # 0.2 to 0.5 %, either sign: seen beyond doubt
        assert abs(m.imbalance.value) > 5 * m.imbalance.error
        assert math.copysign(1, m.imbalance.value) == math.copysign(1, m.truth.imbalance)


def test_error_rates_are_the_slip_in_the_filters_form(
    calibrations: dict[int, Measurement],
) -> None:
    slip = SimConfig().slip
    rows = [(m, filter_form(slip, m.truth.wheel_base)) for m in calibrations.values()]
    check([(m.k_s, world.k_s) for m, world in rows])
    check([(m.k_pivot, world.k_pivot) for m, world in rows])
    check([(m.k_drift, world.k_drift) for m, world in rows])
    check([(m.k_rot, world.k_rot) for m, world in rows])


def test_the_file_gives_the_translator_each_wheel_and_the_filter_covering_rates(
    calibrations: dict[int, Measurement],
) -> None:
    found = calibrations[0]
    calibration = found.calibration()
    k = calibration.metres_per_count
    assert (k.left + k.right) / 2 == pytest.approx(found.K.value)
    assert calibration.imbalance == pytest.approx(found.imbalance.value)
    assert calibration.wheel_base == found.wheel_base.value
    cover = 1 + found.horizon / found.distance  # the residual over the horizon
    assert calibration.noise.k_s == pytest.approx(found.k_s.value * cover)
    assert calibration.noise.k_drift == pytest.approx(found.k_drift.value * cover)
    assert calibration.noise.k_pivot == found.k_pivot.value


def true_headings(seed: int, calibration: Calibration | None) -> tuple[float, float]:
    """How far off the robot's true heading is after `m 20` and after a further `t 360`."""
    robot = RobotConfig()
    sim = SimCore(OPEN_FLOOR, robot, (0.0, 0.0, 0.0), seed=seed, config=SIM)
    vehicle = VehicleCore(robot, calibration=calibration)
    vehicle.step(sim.tick().encoders)
    found = []
    for command, wanted in (("m 20, 1.4, 1.5", 0.0), ("t 360, 180, 360", 2 * math.pi)):
        assert vehicle.command(command).ok
        settled = 0
        while settled < 3:
            motors, pose = vehicle.step(sim.tick().encoders)
            sim.set_motors(motors.left, motors.right)
            idle = pose.move_state == pose.turn_state == "HOLD"
            settled = settled + 1 if idle else 0
        found.append(sim.pose()[2] - wanted)
    return found[0], found[1] - found[0]


def test_a_calibrated_vehicle_drives_where_it_is_told(
    calibrations: dict[int, Measurement],
) -> None:
    # calibrated, what is left of the heading after 20 m and after a full turn is the
    # random slip's (chi-square over the 10 robots); with the nominal geometry it is not
    calibrated, nominal = [], []
    for seed, found in calibrations.items():
        straight, turn = true_headings(seed, found.calibration())
        calibrated += [
            straight**2 / (found.k_drift.value * 20),
            turn**2 / (found.k_rot.value * 2 * math.pi),
        ]
        straight, turn = true_headings(seed, None)
        nominal += [
            straight**2 / (found.k_drift.value * 20),
            turn**2 / (found.k_rot.value * 2 * math.pi),
        ]
    for name, found in (("calibrated", calibrated), ("nominal", nominal)):
        print(f"{name}: chi-square {sum(found[0::2]):.1f} straight, {sum(found[1::2]):.1f} turn")
    assert sum(calibrated[0::2]) < TOP and sum(calibrated[1::2]) < TOP, calibrated
    assert sum(nominal[0::2]) > TOP and sum(nominal[1::2]) > TOP, nominal


@pytest.mark.processes
def test_the_command_prints_its_table_and_writes_the_file(tmp_path: Path) -> None:
    out = tmp_path / "robot-3.yaml"
    done = run_ronde(
        "calibrate", "--seed", "3", "--distance", "20", "--turns", "2", "--out", str(out)
    )
    assert done.returncode == 0, done.stderr
    for name in ("K", "imbalance", "wheel base", "k_s", "k_pivot", "K_drift", "K_rot"):
        assert name in done.stdout
    calibration = load_calibration(out)
    assert calibration.measured is not None and calibration.measured.robot == "sim --seed 3"


@pytest.mark.processes
def test_the_command_refuses_bad_options() -> None:
    for args, option in (
        (["--distance", "-5"], "--distance"),
        (["--turns", "0"], "--turns"),
        (["--seed", "-1"], "--seed"),
        (["--distance", "20", "--turns", "1", "--out", "/nonexistent/dir/cal.yaml"], "--out"),
    ):
        done = run_ronde("calibrate", *args)
        assert done.returncode == 2, (args, done.stderr)
        assert option in done.stderr and "Traceback" not in done.stderr, (args, done.stderr)
