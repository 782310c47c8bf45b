"""Clothoid turns (§4.9): curvature linear in forward displacement, C(s) = k s + C0.

A corner where two straight legs meet with deflection delta is smoothed by a symmetric
pair of clothoids: from the incoming leg the curvature rises from 0 with sharpness k, then
falls back to 0 at the same rate onto the outgoing leg, so heading and curvature are
continuous where the turn meets the legs. When the peak curvature sqrt(k |delta|) would
exceed a maximum c_max, a circular arc of curvature c_max joins the two clothoids.

Driven at a constant forward speed v_s, such a turn is a single `t delta` command: its
ACCEL, MOVE and DECCEL phases are the rising clothoid, the arc and the falling clothoid,
with angular acceleration k v_s^2 and angular speed c_peak v_s (§4.9: k = a / v_s^2).
Angles in radians, lengths in metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

SAMPLES = 2048  # Simpson panels (of two intervals each) for the turn's end point


@dataclass(frozen=True)
class ClothoidTurn:
    """A symmetric clothoid pair, with an arc between when curvature is capped."""

    deflection: float  # rad, positive counter-clockwise
    sharpness: float  # k, rad/m^2: curvature gained per metre along each clothoid
    peak_curvature: float  # rad/m, unsigned: the arc's, or where the two clothoids meet
    spiral_length: float  # m, each clothoid
    arc_length: float  # m, the arc between them, 0 when they meet
    tangent_length: float  # m, from the corner along each leg to where the turn meets it

    @property
    def length(self) -> float:
        """Arc length of the whole turn."""
        return 2 * self.spiral_length + self.arc_length

    def curvature(self, s: npt.ArrayLike) -> np.ndarray:
        """C(s), signed like the deflection, s measured from where the turn leaves the
        incoming leg; 0 on the legs (s < 0 or s > length)."""
        s = np.asarray(s, dtype=float)
        rising = self.sharpness * s
        falling = self.sharpness * (self.length - s)
        c = np.minimum(np.minimum(rising, falling), self.peak_curvature)
        c = np.where((s < 0) | (s > self.length), 0.0, c)
        return math.copysign(1.0, self.deflection) * c

    def heading(self, s: npt.ArrayLike) -> np.ndarray:
        """The heading change from the incoming leg after s metres: the integral of C."""
        s = np.clip(np.asarray(s, dtype=float), 0.0, self.length)
        k, c, spiral = self.sharpness, self.peak_curvature, self.spiral_length
        rise = k * np.minimum(s, spiral) ** 2 / 2
        arc = c * np.clip(s - spiral, 0.0, self.arc_length)
        u = np.clip(s - spiral - self.arc_length, 0.0, spiral)  # metres into the fall
        fall = c * u - k * u**2 / 2
        return math.copysign(1.0, self.deflection) * (rise + arc + fall)

    def angular_speed(self, speed: float) -> float:
        """rad/s at the peak curvature when driven at `speed` m/s: c_peak v_s."""
        return self.peak_curvature * speed

    def angular_accel(self, speed: float) -> float:
        """rad/s^2 along the clothoids when driven at `speed` m/s: k v_s^2 (§4.9)."""
        return self.sharpness * speed**2

    def points(self, panels: int) -> np.ndarray:
        """Where the turn passes, started at the origin heading along +x: an array of
        `panels` + 1 points at s = i L / panels, the integral of (cos, sin) of the heading
        by Simpson's rule, each panel halved."""
        s = np.linspace(0.0, self.length, 2 * panels + 1)
        theta = self.heading(s)
        h = self.length / (2 * panels)
        steps = [
            h / 3 * (f[:-2:2] + 4 * f[1:-1:2] + f[2::2]) for f in (np.cos(theta), np.sin(theta))
        ]
        return np.vstack([np.zeros(2), np.cumsum(np.column_stack(steps), axis=0)])

    def scaled(self, factor: float) -> ClothoidTurn:
        """The same turn drawn `factor` times as large (same deflection)."""
        return ClothoidTurn(
            deflection=self.deflection,
            sharpness=self.sharpness / factor**2,
            peak_curvature=self.peak_curvature / factor,
            spiral_length=self.spiral_length * factor,
            arc_length=self.arc_length * factor,
            tangent_length=self.tangent_length * factor,
        )


def sharpness_for(turn_accel: float, speed: float) -> float:
    """k = a / v_s^2 (§4.9): the sharpness a turn accelerating at `turn_accel` rad/s^2
    draws at forward speed `speed` m/s."""
    return turn_accel / speed**2


def clothoid_turn(deflection: float, sharpness: float, max_curvature: float) -> ClothoidTurn:
    """The symmetric turn of `deflection` rad (|deflection| < pi) with clothoids of
    `sharpness` rad/m^2 and curvature at most `max_curvature` rad/m."""
    if not abs(deflection) < math.pi:
        raise ValueError(f"deflection {deflection!r} rad: a clothoid turn deflects less than pi")
    for name, value in (("sharpness", sharpness), ("max_curvature", max_curvature)):
        if not (math.isfinite(value) and value > 0):
            raise ValueError(f"{name} = {value!r}: expected a positive number")
    magnitude = abs(deflection)
    if magnitude == 0.0:
        return ClothoidTurn(deflection, sharpness, 0.0, 0.0, 0.0, 0.0)
    if sharpness * magnitude <= max_curvature**2:  # the two clothoids meet at the peak
        peak, arc = math.sqrt(sharpness * magnitude), 0.0
    else:  # each clothoid turns c_max^2 / 2k, the arc the rest
        peak = max_curvature
        arc = (magnitude - max_curvature**2 / sharpness) / max_curvature
    spiral = peak / sharpness
    unsigned = ClothoidTurn(magnitude, sharpness, peak, spiral, arc, 0.0)
    x, y = map(float, unsigned.points(SAMPLES)[-1])
    # The turn starts at the origin heading along +x; the corner is where the tangent at
    # its end meets the x axis.
    tangent = x - y * math.cos(magnitude) / math.sin(magnitude)
    return ClothoidTurn(deflection, sharpness, peak, spiral, arc, tangent)
