"""The drive train: wheel motors with an acceleration limit and a watchdog, the robot's own
wheels (true radii and wheel base, drawn per robot within its tolerances), their slip on
the floor, and the quantizing encoders.

Wheel orders are rim speeds (m/s) at the nominal wheel radius: each motor servoes its
wheel's rotation, so a wheel whose true radius differs travels more or less than ordered,
and its encoder, counting rotation, does not notice. Each wheel slips on its own: its
ground travel differs from its rolled travel by a random amount whose variance grows with
the distance that wheel rolls. That is this robot's slip, not the odometric filter's model
(docs/design.md §3.1), whose rates calibration has to find (ronde.calibrate).
"""

from __future__ import annotations

import math

import msgspec
import numpy as np

from ronde.robot import OdometryNoise, RobotConfig

WATCHDOG_SLACK = 1e-9  # s: float tolerance on the watchdog's deadline


def ramp(speed: float, order: float, max_accel: float, dt: float) -> tuple[float, float]:
    """The speed after dt moving toward its order at most max_accel, and the travel over dt
    (exact for the continuous ramp, including one that reaches its order within dt)."""
    gap = order - speed
    if abs(gap) <= max_accel * dt:
        reach = abs(gap) / max_accel if gap else 0.0
        return order, (speed + order) / 2 * reach + order * (dt - reach)
    end = speed + math.copysign(max_accel * dt, gap)
    return end, (speed + end) / 2 * dt


class WheelMotors:
    """Left and right wheel motors: orders clipped, speeds ramped, orders dropped when stale."""

    def __init__(self, max_speed: float, max_accel: float, watchdog: float) -> None:
        self.max_speed = max_speed
        self.max_accel = max_accel
        self.watchdog = watchdog
        self.orders = (0.0, 0.0)
        self.speeds = (0.0, 0.0)
        self._ordered_at = 0.0

    def order(self, left: float, right: float, t: float) -> None:
        """New rim speed orders (m/s), clipped to the motors' maximum, stamped at sim time t."""
        if not (math.isfinite(left) and math.isfinite(right)):
            raise ValueError(f"wheel orders must be finite numbers, got ({left}, {right})")
        limit = self.max_speed
        self.orders = (max(-limit, min(limit, float(left))), max(-limit, min(limit, float(right))))
        self._ordered_at = t

    def step(self, t: float, dt: float) -> tuple[float, float]:
        """Run the motors from sim time t for dt; return each wheel's rim travel (m)."""
        if t - self._ordered_at >= self.watchdog - WATCHDOG_SLACK:
            self.orders = (0.0, 0.0)
        (left, right), (left_order, right_order) = self.speeds, self.orders
        left, left_travel = ramp(left, left_order, self.max_accel, dt)
        right, right_travel = ramp(right, right_order, self.max_accel, dt)
        self.speeds = (left, right)
        return left_travel, right_travel

    def stall(self) -> None:
        """The wheels are held still (the body is blocked); the orders stand."""
        self.speeds = (0.0, 0.0)

    def stop(self) -> None:
        """Orders and speeds to zero at once (a collision)."""
        self.orders = (0.0, 0.0)
        self.speeds = (0.0, 0.0)


def wheel_motion(left: float, right: float, wheel_base: float) -> tuple[float, float]:
    """dS = (sr + sl) / 2, dtheta = (sr - sl) / w from the wheels' rim travels (§4.7)."""
    return (right + left) / 2, (right - left) / wheel_base


def slip(travel: float, rate: float, z: float) -> float:
    """A wheel's ground travel when it rolls `travel` metres: travel + N(0, rate |travel|),
    from one standard normal draw z."""
    return travel + math.sqrt(rate * abs(travel)) * z


class WheelTolerances(msgspec.Struct, frozen=True, kw_only=True):
    """How far a robot's wheels may be from their nominal geometry (fractions): the size of
    the radius imbalance (either sign), the mean radius error and the wheel-base error."""

    imbalance: tuple[float, float] = (0.002, 0.005)  # |e| within, e = (r_right - r_left) / r
    radius: float = 0.003  # |mean true radius / nominal - 1| up to this
    wheel_base: float = 0.015  # |true wheel base / nominal - 1| up to this


EXACT = WheelTolerances(imbalance=(0.0, 0.0), radius=0.0, wheel_base=0.0)


class Wheels(msgspec.Struct, frozen=True, kw_only=True):
    """A robot's true wheels: the radius of each (m) and the distance between their contact
    points (m)."""

    left_radius: float
    right_radius: float
    wheel_base: float

    @classmethod
    def nominal(cls, robot: RobotConfig, imbalance: float = 0.0) -> Wheels:
        """The robot's nominal wheels, radii r (1 - e/2) left and r (1 + e/2) right."""
        r = robot.wheel_radius
        return cls(
            left_radius=r * (1 - imbalance / 2),
            right_radius=r * (1 + imbalance / 2),
            wheel_base=robot.wheel_base,
        )

    @property
    def imbalance(self) -> float:
        """e = (r_right - r_left) / mean radius."""
        return 2 * (self.right_radius - self.left_radius) / (self.right_radius + self.left_radius)


def filter_form(slip_rate: float, wheel_base: float) -> OdometryNoise:
    """Each wheel's slip (variance `slip_rate` per metre rolled) in the odometric filter's
    form (docs/design.md §3.1), exact on a straight run and turning on the spot: k_s = rate / 2,
    k_pivot = rate w / 4, k_drift = 2 rate / w^2, k_rot = rate / w. On an arc it differs."""
    w = wheel_base
    return OdometryNoise(
        k_s=slip_rate / 2,
        k_pivot=slip_rate * w / 4,
        k_drift=2 * slip_rate / w**2,
        k_rot=slip_rate / w,
    )


def draw_wheels(
    robot: RobotConfig, tolerances: WheelTolerances, rng: np.random.Generator
) -> Wheels:
    """One robot's true wheels, drawn uniformly within the tolerances: an imbalance e of
    either sign and size within `imbalance`, a mean radius r (1 + s) and a wheel base
    w (1 + b) with |s| and |b| within theirs."""
    low, high = tolerances.imbalance
    size, sign, s, b = rng.uniform(size=4).tolist()
    e = (low + (high - low) * size) * (1.0 if sign < 0.5 else -1.0)
    r = robot.wheel_radius * (1 + tolerances.radius * (2 * s - 1))
    return Wheels(
        left_radius=r * (1 - e / 2),
        right_radius=r * (1 + e / 2),
        wheel_base=robot.wheel_base * (1 + tolerances.wheel_base * (2 * b - 1)),
    )


class EncoderCounter:
    """Cumulative counts of both wheels' rotations, floored to whole counts (§4.7).

    `counts_per_radian` = encoder counts per motor revolution x gear ratio / 2 pi.
    """

    def __init__(self, counts_per_radian: float) -> None:
        self.counts_per_radian = counts_per_radian
        self._left = 0.0
        self._right = 0.0

    def turn(self, left: float, right: float) -> None:
        """The wheels turned by these angles (rad)."""
        self._left += left * self.counts_per_radian
        self._right += right * self.counts_per_radian

    @property
    def counts(self) -> tuple[int, int]:
        return math.floor(self._left), math.floor(self._right)
