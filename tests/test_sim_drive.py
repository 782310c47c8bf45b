"""The drive train: motor ramps and watchdog, wheel kinematics, the robot's own wheels and
their slip, encoder quantization."""

import itertools
import math

import numpy as np
import pytest

from ronde.robot import RobotConfig
from ronde.sim.drive import (
    EncoderCounter,
    WheelMotors,
    Wheels,
    WheelTolerances,
    draw_wheels,
    filter_form,
    ramp,
    slip,
    wheel_motion,
)

DT = 0.004


def motors() -> WheelMotors:
    return WheelMotors(max_speed=1.5, max_accel=2.0, watchdog=0.5)


def run(m: WheelMotors, t0: float, steps: int) -> list[tuple[float, float]]:
    return [m.step(t0 + i * DT, DT) for i in range(steps)]


def test_ramp_moves_toward_the_order_at_most_the_acceleration():
    assert ramp(0.0, 1.0, 2.0, DT) == pytest.approx((0.008, 0.004 * DT))
    assert ramp(0.5, -1.0, 2.0, DT) == pytest.approx((0.492, 0.496 * DT))
    assert ramp(0.7, 0.7, 2.0, DT) == pytest.approx((0.7, 0.7 * DT))


def test_ramp_travel_is_exact_when_the_order_is_reached_within_the_step():
    # from 0.996 m/s to 1.0 m/s takes half the step at 2 m/s^2
    speed, travel = ramp(0.996, 1.0, 2.0, DT)
    assert speed == 1.0
    assert travel == pytest.approx(0.998 * DT / 2 + 1.0 * DT / 2)


def test_orders_are_clipped_to_the_maximum_wheel_speed():
    m = motors()
    m.order(3.0, -7.0, 0.0)
    assert m.orders == (1.5, -1.5)


def test_non_finite_orders_are_refused():
    with pytest.raises(ValueError, match="finite"):
        motors().order(math.nan, 0.0, 0.0)


def test_acceleration_is_limited_and_travel_follows_the_ramp():
    m = motors()
    m.order(1.0, -0.5, 0.0)
    travels = run(m, 0.0, 10)
    assert m.speeds == pytest.approx((0.08, -0.08))  # 10 steps of 2 m/s^2 x 4 ms
    assert sum(left for left, _ in travels) == pytest.approx(0.5 * 2.0 * (10 * DT) ** 2)
    run(m, 10 * DT, 100)
    assert m.speeds == pytest.approx((0.88, -0.5))
    m.order(-1.0, -1.0, 110 * DT)
    speeds = [m.speeds[0]]
    for i in range(50):
        m.step((110 + i) * DT, DT)
        speeds.append(m.speeds[0])
    changes = [b - a for a, b in itertools.pairwise(speeds)]
    assert changes == pytest.approx([-2.0 * DT] * 50)


def test_watchdog_drops_stale_orders_after_half_a_second():
    m = motors()
    m.order(0.4, 0.4, 0.0)
    run(m, 0.0, 124)  # steps starting at 0.000 .. 0.492 s
    assert m.orders == (0.4, 0.4)
    m.step(124 * DT, DT)  # starts at 0.496 s
    assert m.orders == (0.4, 0.4)
    m.step(125 * DT, DT)  # starts at 0.500 s: no order for 0.5 s
    assert m.orders == (0.0, 0.0)
    assert m.speeds[0] == pytest.approx(0.4 - 2.0 * DT)


def test_a_fresh_order_feeds_the_watchdog():
    m = motors()
    m.order(0.4, 0.4, 0.0)
    run(m, 0.0, 100)
    m.order(0.4, 0.4, 100 * DT)
    run(m, 100 * DT, 100)
    assert m.orders == (0.4, 0.4)


def test_stall_keeps_orders_and_stop_drops_them():
    m = motors()
    m.order(1.0, 1.0, 0.0)
    run(m, 0.0, 50)
    m.stall()
    assert (m.orders, m.speeds) == ((1.0, 1.0), (0.0, 0.0))
    m.stop()
    assert (m.orders, m.speeds) == ((0.0, 0.0), (0.0, 0.0))


def test_wheel_motion_is_sum_and_difference():
    assert wheel_motion(0.1, 0.3, 0.5) == pytest.approx((0.2, 0.4))
    assert wheel_motion(-0.2, 0.2, 0.6) == pytest.approx((0.0, 0.4 / 0.6))


def test_a_wheel_slips_by_a_variance_proportional_to_its_travel():
    rate = 1e-4
    assert slip(0.01, rate, 0.0) == 0.01
    assert slip(0.01, rate, 1.5) == pytest.approx(0.01 + 1.5 * math.sqrt(1e-4 * 0.01))
    assert slip(-0.02, rate, -1.0) == pytest.approx(-0.02 - math.sqrt(1e-4 * 0.02))
    assert slip(0.0, rate, 3.0) == 0.0


def test_wheels_are_drawn_within_their_tolerances():
    robot = RobotConfig()
    tolerances = WheelTolerances(imbalance=(0.002, 0.005), radius=0.003, wheel_base=0.015)
    rng = np.random.default_rng(3)
    drawn = [draw_wheels(robot, tolerances, rng) for _ in range(200)]
    assert all(0.002 - 1e-12 <= abs(w.imbalance) <= 0.005 + 1e-12 for w in drawn)
    assert 60 < sum(w.imbalance > 0 for w in drawn) < 140  # either sign, about as often
    for w in drawn:
        assert abs((w.left_radius + w.right_radius) / 2 / robot.wheel_radius - 1) <= 0.003 + 1e-12
        assert abs(w.wheel_base / robot.wheel_base - 1) <= 0.015 + 1e-12
    exact = WheelTolerances(imbalance=(0.0, 0.0), radius=0.0, wheel_base=0.0)
    assert draw_wheels(robot, exact, rng) == Wheels.nominal(robot)


def test_nominal_wheels_with_an_imbalance():
    wheels = Wheels.nominal(RobotConfig(wheel_radius=0.1, wheel_base=0.5), imbalance=0.004)
    assert (wheels.left_radius, wheels.right_radius) == pytest.approx((0.0998, 0.1002))
    assert wheels.imbalance == pytest.approx(0.004)
    assert wheels.wheel_base == 0.5


def test_the_slip_in_the_filters_form():
    # straight, each wheel rolling 1 m: var dS = 2 rate / 4, var dtheta = 2 rate / w^2;
    # on the spot, dtheta = 1 rad: each wheel rolls w / 2
    rate, w = 2e-5, 0.5
    form = filter_form(rate, w)
    assert form.k_s * 1.0 == pytest.approx(2 * rate / 4)
    assert form.k_drift * 1.0 == pytest.approx(2 * rate / w**2)
    assert form.k_rot * 1.0 == pytest.approx(2 * rate * (w / 2) / w**2)
    assert form.k_pivot * 1.0 == pytest.approx(2 * rate * (w / 2) / 4)


def test_encoders_floor_the_cumulative_count_and_keep_the_remainder():
    counter = EncoderCounter(counts_per_radian=10.0)
    for _ in range(10):
        counter.turn(0.035, -0.035)  # 0.35 counts a step
    assert counter.counts == (3, -4)  # floor(3.5), floor(-3.5)
    assert all(isinstance(c, int) for c in counter.counts)
