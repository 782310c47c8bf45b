"""The translator (§4.6-4.8): a differential drive seen as a virtual vehicle.

Encoder counts of the two power wheels become forward displacement and rotation; orders
for translation and rotation speed become rim speeds of the two wheels.
"""

from __future__ import annotations

from ronde.robot import RobotConfig


class Translator:
    """Converts between wheel space and the virtual vehicle for a wheel base w."""

    def __init__(self, robot: RobotConfig) -> None:
        self.metres_per_count = robot.metres_per_count  # K (§4.7)
        self.wheel_base = robot.wheel_base  # w
        self.max_wheel_speed = robot.max_wheel_speed

    def displacement(self, d_left: int, d_right: int) -> tuple[float, float]:
        """(dS, dtheta) from encoder count changes (§4.7).

        dS = K (dCr + dCl) / 2, dtheta = K (dCr - dCl) / w.
        """
        k = self.metres_per_count
        return k * (d_right + d_left) / 2, k * (d_right - d_left) / self.wheel_base

    def wheel_speeds(self, v_s: float, v_theta: float) -> tuple[float, float]:
        """Rim speeds (v_left, v_right) for a translation and rotation speed (§4.8)."""
        half = v_theta * self.wheel_base / 2
        return v_s - half, v_s + half

    def body_speeds(self, v_left: float, v_right: float) -> tuple[float, float]:
        """(v_s, v_theta) of the vehicle whose wheels run at these rim speeds (§4.8 inverted)."""
        return (v_right + v_left) / 2, (v_right - v_left) / self.wheel_base

    def motor_orders(self, v_s: float, v_theta: float) -> tuple[float, float]:
        """Rim speeds for an order, both scaled down together if one exceeds the motors' limit.

        Scaling both keeps the commanded curvature v_theta / v_s.
        """
        left, right = self.wheel_speeds(v_s, v_theta)
        fastest = max(abs(left), abs(right))
        if fastest <= self.max_wheel_speed:
            return left, right
        scale = self.max_wheel_speed / fastest
        return left * scale, right * scale
