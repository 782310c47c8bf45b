"""The translator (§4.6-4.8): a differential drive seen as a virtual vehicle.

Encoder counts of the two power wheels become forward displacement and rotation; orders
for translation and rotation speed become orders for the two wheel motors. The geometry is
the robot's nominal one, or a calibration's (ronde.calibration): metres per count of each
wheel and the effective wheel base.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from ronde.robot import RobotConfig

if TYPE_CHECKING:
    from ronde.calibration import Calibration


class Translator:
    """Converts between wheel space and the virtual vehicle for a wheel base w."""

    def __init__(self, robot: RobotConfig, calibration: Calibration | None = None) -> None:
        nominal = robot.metres_per_count
        if calibration is None:
            self.k_left = self.k_right = nominal  # K of each wheel (§4.7)
            self.wheel_base = robot.wheel_base  # w
        else:
            self.k_left = calibration.metres_per_count.left
            self.k_right = calibration.metres_per_count.right
            self.wheel_base = calibration.wheel_base
        # A motor order is a rim speed at the nominal radius: a wheel whose count is worth
        # k metres travels k / nominal metres per metre ordered.
        self._order_scale = (nominal / self.k_left, nominal / self.k_right)
        self.max_wheel_speed = robot.max_wheel_speed

    @property
    def metres_per_count(self) -> float:
        """K, the mean of the two wheels' metres per count (§4.7)."""
        return (self.k_left + self.k_right) / 2

    def displacement(self, d_left: int, d_right: int) -> tuple[float, float]:
        """(dS, dtheta) from encoder count changes (§4.7), each wheel with its own K.

        dS = (K_r dCr + K_l dCl) / 2, dtheta = (K_r dCr - K_l dCl) / w.
        """
        left, right = self.k_left * d_left, self.k_right * d_right
        return (right + left) / 2, (right - left) / self.wheel_base

    def wheel_speeds(self, v_s: float, v_theta: float) -> tuple[float, float]:
        """Ground speeds (v_left, v_right) for a translation and rotation speed (§4.8)."""
        half = v_theta * self.wheel_base / 2
        return v_s - half, v_s + half

    def body_speeds(self, v_left: float, v_right: float) -> tuple[float, float]:
        """(v_s, v_theta) of the vehicle whose wheels run at these ground speeds (§4.8
        inverted)."""
        return (v_right + v_left) / 2, (v_right - v_left) / self.wheel_base

    def motor_orders(self, v_s: float, v_theta: float) -> tuple[float, float]:
        """Motor orders (rim speeds at the nominal radius) for an order, both scaled down
        together if one exceeds the motors' limit.

        Scaling both keeps the commanded curvature v_theta / v_s.
        """
        left, right = self.wheel_speeds(v_s, v_theta)
        left, right = left * self._order_scale[0], right * self._order_scale[1]
        fastest = max(abs(left), abs(right))
        if fastest <= self.max_wheel_speed:
            return left, right
        scale = self.max_wheel_speed / fastest
        return left * scale, right * scale
