"""The translator of a differential drive (§4.7-4.8), nominal and calibrated."""

from __future__ import annotations

import math

import pytest

from ronde.calibration import Calibration, WheelPair
from ronde.robot import OdometryNoise, RobotConfig
from ronde.vehicle.translator import Translator

ROBOT = RobotConfig(wheel_base=0.5, wheel_radius=0.1, encoder_counts=500, gear_ratio=4.0)
K = 2 * math.pi * 0.1 / 2000  # metres per count


def test_metres_per_count_is_the_robots() -> None:
    assert Translator(ROBOT).metres_per_count == pytest.approx(K)


@pytest.mark.parametrize(
    ("d_left", "d_right", "dS", "dth"),
    [
        (1000, 1000, 1000 * K, 0.0),
        (-400, -400, -400 * K, 0.0),
        (-300, 300, 0.0, 600 * K / 0.5),
        (200, 0, 100 * K, -200 * K / 0.5),
        (0, 0, 0.0, 0.0),
    ],
)
def test_displacement_from_encoder_counts(d_left: int, d_right: int, dS: float, dth: float) -> None:
    assert Translator(ROBOT).displacement(d_left, d_right) == pytest.approx((dS, dth))


def test_wheel_speeds_of_a_turn_on_the_spot_and_an_arc() -> None:
    translator = Translator(ROBOT)
    assert translator.wheel_speeds(0.0, 1.0) == pytest.approx((-0.25, 0.25))
    assert translator.wheel_speeds(0.4, -0.8) == pytest.approx((0.6, 0.2))


@pytest.mark.parametrize(("v_s", "v_theta"), [(0.3, 0.0), (-0.2, 0.5), (0.0, -1.0), (1.0, 2.0)])
def test_speeds_round_trip(v_s: float, v_theta: float) -> None:
    translator = Translator(ROBOT)
    assert translator.body_speeds(*translator.wheel_speeds(v_s, v_theta)) == pytest.approx(
        (v_s, v_theta)
    )


def test_counts_of_a_wheel_travel_give_back_the_motion() -> None:
    translator = Translator(ROBOT)
    left, right = translator.wheel_speeds(0.3, 0.4)
    dS, dth = translator.displacement(round(left / K), round(right / K))
    assert dS == pytest.approx(0.3, abs=K)
    assert dth == pytest.approx(0.4, abs=2 * K / 0.5)


def test_motor_orders_within_the_limit_are_unchanged() -> None:
    translator = Translator(ROBOT)
    assert translator.motor_orders(0.5, 1.0) == translator.wheel_speeds(0.5, 1.0)


def test_motor_orders_are_scaled_together_keeping_the_curvature() -> None:
    translator = Translator(ROBOT)
    left, right = translator.motor_orders(1.4, 2.0)  # right wheel would run at 1.9 m/s
    assert max(abs(left), abs(right)) == pytest.approx(ROBOT.max_wheel_speed)
    v_s, v_theta = translator.body_speeds(left, right)
    assert v_theta / v_s == pytest.approx(2.0 / 1.4)
    left, right = translator.motor_orders(-1.0, -4.0)
    assert max(abs(left), abs(right)) == pytest.approx(ROBOT.max_wheel_speed)
    v_s, v_theta = translator.body_speeds(left, right)
    assert v_theta / v_s == pytest.approx(4.0)


CALIBRATED = Calibration(
    version=1,
    metres_per_count=WheelPair(left=K * 0.998, right=K * 1.003),
    wheel_base=0.51,
    noise=OdometryNoise(),
)


def test_a_calibration_gives_each_wheel_its_own_metres_per_count() -> None:
    translator = Translator(ROBOT, CALIBRATED)
    assert translator.metres_per_count == pytest.approx(K * 1.0005)
    dS, dth = translator.displacement(1000, 1000)
    assert dS == pytest.approx(1000 * K * (0.998 + 1.003) / 2)
    assert dth == pytest.approx(1000 * K * (1.003 - 0.998) / 0.51)  # the imbalance curves it
    assert translator.displacement(-300, 300)[1] == pytest.approx(300 * K * 2.001 / 0.51)


def test_calibrated_motor_orders_are_rim_speeds_at_the_nominal_radius() -> None:
    # the right wheel goes 0.3 % further per turn than nominal: it is ordered 0.3 % slower
    translator = Translator(ROBOT, CALIBRATED)
    left, right = translator.motor_orders(0.5, 0.0)
    assert (left, right) == pytest.approx((0.5 / 0.998, 0.5 / 1.003))
    ground = translator.body_speeds(left * 0.998, right * 1.003)
    assert ground == pytest.approx((0.5, 0.0))
    left, right = translator.motor_orders(0.0, 1.0)  # the calibrated wheel base
    assert translator.body_speeds(left * 0.998, right * 1.003) == pytest.approx((0.0, 1.0))
    assert right * 1.003 == pytest.approx(0.51 / 2)
