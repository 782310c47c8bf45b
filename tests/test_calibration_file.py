"""The calibration file (ronde.calibration): written, read back, refused when wrong with
file:line:column and field, and handed by `ronde run` to its vehicle."""

from __future__ import annotations

from pathlib import Path

import pytest

from ronde.calibration import (
    VERSION,
    Calibration,
    CalibrationRun,
    WheelPair,
    dump_calibration,
    load_calibration,
    parse_calibration,
)
from ronde.demo import DEMO_BUILDING
from ronde.diagnostics import InvalidInput
from ronde.missions.taskfile import load_mission
from ronde.places.load import load_network
from ronde.robot import OdometryNoise
from ronde.run import RobotRun, RunSpec, hosted_robots

from helpers import DATA, run_ronde

CALIBRATION = Calibration(
    version=VERSION,
    metres_per_count=WheelPair(left=6.2645e-05, right=6.2891123456789e-05),
    wheel_base=0.60912,
    noise=OdometryNoise(k_s=7.3e-06, k_pivot=2.2e-06, k_drift=8.1e-05, k_rot=2.4e-05),
    measured=CalibrationRun(
        robot="sim --seed 0", distance=600.0, rotation=125.66, horizon=30.0, horizon_rotation=6.28
    ),
)
GOOD = """\
version: 1
metres_per_count: {left: 6.2e-05, right: 6.3e-05}
wheel_base: 0.6
noise: {k_s: 7.0e-06, k_pivot: 2.0e-06, k_drift: 8.0e-05, k_rot: 2.0e-05}
"""


def messages(text: str) -> list[str]:
    with pytest.raises(InvalidInput) as caught:
        parse_calibration(text, "cal.yaml")
    return [str(d) for d in caught.value.diagnostics]


def test_a_written_calibration_reads_back_exactly(tmp_path: Path) -> None:
    path = tmp_path / "cal.yaml"
    path.write_text(dump_calibration(CALIBRATION))
    assert load_calibration(path) == CALIBRATION
    assert "# m^2 per m travelled" in path.read_text()  # its units are written beside it


def test_the_measured_block_is_optional() -> None:
    calibration = parse_calibration(GOOD, "cal.yaml")
    assert calibration.measured is None
    assert calibration.metres_per_count == WheelPair(left=6.2e-05, right=6.3e-05)
    assert calibration.imbalance == pytest.approx((6.3e-05 - 6.2e-05) / 6.25e-05)


def test_every_mistake_is_named_with_its_line_and_field() -> None:
    text = """\
version: 2
metres_per_count: {left: 0.0, rigth: 6.3e-05}
wheel_base: wide
noise: {k_s: -1.0e-06, k_drift: 8.0e-05, k_rot: 2.0e-05}
measured: {robot: r, distance: 1, rotation: 1, horizon: 1}
"""
    found = messages(text)
    assert any(m.startswith("cal.yaml:2:") and "rigth" in m and "right" in m for m in found)
    assert any(m.startswith("cal.yaml:3:") and "wheel_base" in m for m in found)
    assert any(m.startswith("cal.yaml:5:") and "horizon_rotation" in m for m in found), found


def test_the_rules_beyond_types() -> None:
    text = """\
version: 2
metres_per_count: {left: 6.2e-05, right: 6.3e-05}
wheel_base: 0.6
noise: {k_s: -1.0e-06, k_drift: 8.0e-05, k_rot: 2.0e-05}
"""
    found = messages(text)
    assert any(m.startswith("cal.yaml:1:") and "version 2" in m for m in found), found
    assert any("noise.k_s: must be 0 or more" in m for m in found), found
    assert any("noise.k_pivot: missing required field" in m for m in found), found
    zero = messages(GOOD.replace("left: 6.2e-05", "left: 0.0"))
    assert any(m.startswith("cal.yaml:2:") and "metres_per_count.left" in m for m in zero), zero
    assert any("must be positive" in m for m in zero), zero


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("", "empty file"),
        ("- 1\n- 2\n", "expected a calibration (a mapping"),
        ("version: 1\nversion: 1\n", "duplicate"),
    ],
)
def test_files_that_are_not_a_calibration(text: str, expected: str) -> None:
    found = messages(text)
    assert any(expected in m for m in found), found


def test_a_missing_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(InvalidInput, match="no such file"):
        load_calibration(tmp_path / "none.yaml")


@pytest.mark.processes
def test_the_vehicle_and_the_run_refuse_a_bad_file_before_starting(tmp_path: Path) -> None:
    bad = DATA / "calibration" / "typos.yaml"
    mission = DATA / "missions" / "patrol.mission"
    for args in (
        ["vehicle", "--calibration", str(bad)],
        ["run", str(mission), "--calibration", str(bad), "--out", str(tmp_path)],
    ):
        done = run_ronde(*args, timeout=30)
        assert done.returncode == 2, (args, done.stderr)
        assert f"{bad}:3:" in done.stderr and "Traceback" not in done.stderr, done.stderr


def test_the_run_hands_its_vehicle_the_calibration(tmp_path: Path) -> None:
    """The sim hosts the run's vehicle controllers, each with its robot's calibration."""
    mission_file = DATA / "missions" / "patrol.mission"
    network = load_network(DEMO_BUILDING)
    mission = load_mission(mission_file, network)
    calibration = tmp_path / "cal.yaml"
    calibration.write_text(dump_calibration(CALIBRATION))
    robot = RobotRun("r1", "dock", mission, mission_file, calibration)
    uncalibrated = RobotRun("r2", "dock", mission, mission_file)
    robots = (robot, uncalibrated)
    spec = RunSpec(places=DEMO_BUILDING, network=network, robots=robots, out=tmp_path)
    assert hosted_robots(spec) == [("r1", "dock", CALIBRATION), ("r2", "dock", None)]
