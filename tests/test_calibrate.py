"""`ronde calibrate`: the paper's calibration runs find the simulated robot's parameters."""

from __future__ import annotations

import pytest

from ronde.calibrate import Calibration, calibrate
from ronde.robot import RobotConfig
from ronde.sim.core import SimConfig

from helpers import run_ronde

ROBOT = RobotConfig()


@pytest.fixture(scope="module")
def unbalanced() -> tuple[SimConfig, Calibration]:
    sim = SimConfig(sonars_on=False, beacons_on=False, radius_imbalance=0.004)
    return sim, calibrate(ROBOT, sim, runs=60)


def test_k_and_wheel_base_are_found(unbalanced: tuple[SimConfig, Calibration]) -> None:
    _, found = unbalanced
    assert found.K.value == pytest.approx(ROBOT.metres_per_count, rel=1e-3)
    assert found.wheel_base.value == pytest.approx(ROBOT.wheel_base, rel=1e-3)


def test_the_wheel_imbalance_shows_as_heading_drift(
    unbalanced: tuple[SimConfig, Calibration],
) -> None:
    sim, found = unbalanced
    expected = sim.radius_imbalance / ROBOT.wheel_base  # rad per metre, curving left
    assert abs(found.drift.value - expected) < 4 * found.drift.error
    assert found.drift.value > 5 * found.drift.error


def test_error_rates_match_the_simulated_world(unbalanced: tuple[SimConfig, Calibration]) -> None:
    sim, found = unbalanced
    for estimate, world in (
        (found.k_s, sim.noise.k_s),
        (found.k_drift, sim.noise.k_drift),
        (found.k_rot, sim.noise.k_rot),
    ):
        assert abs(estimate.value - world) < 4 * estimate.error, (estimate, world)


@pytest.mark.processes
def test_the_command_prints_its_table_and_refuses_bad_options() -> None:
    done = run_ronde("calibrate", "--runs", "5")
    assert done.returncode == 0, done.stderr
    for name in ("K", "wheel base", "heading drift", "K_drift", "K_rot"):
        assert name in done.stdout
    bad = run_ronde("calibrate", "--imbalance", "5")
    assert bad.returncode == 2
    assert "--imbalance" in bad.stderr and "Traceback" not in bad.stderr
