"""The drive train: wheel motors with an acceleration limit and a watchdog, the wheels'
kinematics and slip, and the quantizing encoders.

Wheel orders are rim speeds (m/s) at the nominal wheel radius: each motor servoes its
wheel's rotation, so a wheel whose true radius differs travels more or less than ordered,
and its encoder, counting rotation, does not notice.
"""

from __future__ import annotations

import math

from ronde.robot import OdometryNoise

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


def slip(
    ds: float, dtheta: float, noise: OdometryNoise, z_s: float, z_theta: float
) -> tuple[float, float]:
    """The true motion: dS + N(0, k_s |dS|), dtheta + N(0, k_rot |dtheta| + k_drift |dS|)
    (DESIGN §3), from two standard normal draws z_s, z_theta."""
    var_s = noise.k_s * abs(ds)
    var_theta = noise.k_rot * abs(dtheta) + noise.k_drift * abs(ds)
    return ds + math.sqrt(var_s) * z_s, dtheta + math.sqrt(var_theta) * z_theta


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
