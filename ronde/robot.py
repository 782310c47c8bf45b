"""The robot's geometry and odometric error model: configuration shared by sim and vehicle.

Defaults follow the paper's Robuter (§4.6): 80 cm wide, 120 cm long, origin mid-way
between the power wheels, 24 sonars. Lengths in metres, angles in radians.
"""

from __future__ import annotations

import math

import msgspec


class SonarMount(msgspec.Struct, frozen=True, kw_only=True):
    """A sonar's pose in the vehicle frame."""

    x: float
    y: float
    theta: float


class OdometryNoise(msgspec.Struct, frozen=True, kw_only=True):
    """Variance rates of the odometric filter's error model (docs/design.md §3.1).

    Per cycle with displacement dS and rotation dtheta:
    var_S = k_s |dS| + k_pivot |dtheta|, heading variance += k_drift |dS| + k_rot |dtheta|.
    k_pivot is the point between the wheels wandering along the heading as the robot turns
    (its wheels slip as they roll, turning on the spot too); the others are docs/design.md §3.1's.
    A calibration file (ronde.calibration) gives the rates of one measured robot. The
    defaults are an uncalibrated robot's: besides random slip they cover what wheel
    tolerances of a few tenths of a percent in radius and imbalance and 1.5 % in wheel base
    leave over about 5 m and one full turn between two position fixes: 7 mm per metre,
    2 mm per radian turned, 1.2 deg per metre of drift, 6 deg per full turn (1 sigma). The
    paper's Robuter (§4.5) measured about 1 deg^2/m of drift and 5 deg per turn.
    """

    k_s: float = 0.007**2  # m^2 per m travelled
    k_pivot: float = 0.002**2  # m^2 per rad turned
    k_drift: float = math.radians(1.2) ** 2  # rad^2 per m travelled
    k_rot: float = math.radians(6.0) ** 2 / (2 * math.pi)  # rad^2 per rad turned


def sonar_ring(
    front: float = 0.9, rear: float = 0.3, width: float = 0.8, count: int = 24
) -> tuple[SonarMount, ...]:
    """Sonars spread evenly in bearing on the body's outline, facing outward.

    The body reaches `front` ahead of the wheel axis and `rear` behind it.
    """
    half = width / 2
    mounts = []
    for i in range(count):
        bearing = 2 * math.pi * i / count
        c, s = math.cos(bearing), math.sin(bearing)
        scale = min(
            (front if c > 0 else rear) / abs(c) if abs(c) > 1e-9 else math.inf,
            half / abs(s) if abs(s) > 1e-9 else math.inf,
        )
        mounts.append(SonarMount(x=c * scale, y=s * scale, theta=bearing))
    return tuple(mounts)


class RobotConfig(msgspec.Struct, frozen=True, kw_only=True):
    """A differential-drive vehicle: body, wheels, encoders, motors, sonar ring."""

    length: float = 1.2
    width: float = 0.8
    rear_overhang: float = 0.3  # body extends this far behind the wheel axis
    wheel_base: float = 0.6
    wheel_radius: float = 0.1
    encoder_counts: int = 1000  # counts per motor revolution
    gear_ratio: float = 10.0  # motor revolutions per wheel revolution
    max_wheel_speed: float = 1.5  # m/s at the rim
    max_wheel_accel: float = 2.0  # m/s^2 at the rim
    noise: OdometryNoise = OdometryNoise()
    sonars: tuple[SonarMount, ...] = sonar_ring()
    sonar_half_angle: float = math.radians(12.5)
    sonar_max_range: float = 5.0
    sonar_sigma: float = 0.01
    sonar_dropout: float = 0.02
    sonar_period: float = 0.060
    beacon_max_range: float = 8.0
    beacon_sigma_range: float = 0.02
    beacon_sigma_bearing: float = math.radians(1.0)
    report_every: int = 3  # vehicle cycles between two sensor reports (docs/design.md §1.1)

    @property
    def metres_per_count(self) -> float:
        """K = 2 pi R / (N r): metres of rim travel per encoder count (§4.7)."""
        return 2 * math.pi * self.wheel_radius / (self.encoder_counts * self.gear_ratio)
