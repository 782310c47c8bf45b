"""Localization from walls (§5): sonar readings of pre-stored surfaces, turned into
corrections of the pose, each reading used once.

A reading counts as one of a pre-stored surface when the composite model matched it to a
confident segment (confidence >= CONFIDENT) that a map surface explains, and its foot lies
on that surface or on an expected surface in line with it. Such readings wait, per surface,
until they make a good observation: two or more whose feet lie SPAN apart along the surface
and find its normal to within ALPHA_SIGMA give a segment whose (rho, alpha) is compared
with the surface's ("wall", 2-D); readings that do not, once the oldest has waited HOLD
(long enough for its sensor to fire again, one ring turn), go as ranges ("wall-range",
1-D, one each). The
readings of one observation come from several instants, and the pose window
(ronde.perception.window) holds the joint covariance of the estimates at those instants and
now, so the correction of the current estimate
counts the odometric error between them and the corrections made meanwhile; no reading
goes into two observations, so none is counted twice. The fused model segments are never
the observation: their parameters mix readings from many past poses, whose errors are
correlated with the current one in a way no covariance here describes.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from ronde.perception import segments
from ronde.perception.corrections import Observation, wall_range, wall_segment
from ronde.perception.lines import difference
from ronde.perception.readings import Reading, again
from ronde.perception.walls import Surface, on_surface
from ronde.perception.window import PoseWindow
from ronde.robot import RobotConfig

CONFIDENT = 3  # the confidence a model segment needs for its readings to correct the pose
SPAN = 0.3  # m between feet along the surface for a segment observation
SPAN_SLACK = 1e-9  # m: more than rounding can add to the feet's spread along a fit
HOLD = 1.5  # s a reading waits for partners
ALPHA_SIGMA = math.radians(3.0)  # a segment's normal known to within this, or ranges instead
SIGMAS_2ND = 3.0  # direction errors up to this many sigma keep a segment's rho linear
FOOT_SIGMAS = 3.0  # a foot within this many sigma (range and pose) of a surface's line
FOOT_SLACK = 0.15  # m, beyond those sigmas (a floor, as walls.POSE_FLOOR)
COLLINEAR = (1e-3, 1e-4)  # m, rad: surfaces in line with each other


@dataclass(frozen=True)
class WallReading:
    reading: Reading
    surface: Surface


def in_line(a: Surface, b: Surface) -> bool:
    """Whether two surfaces lie on one line."""
    rho, alpha = np.abs(difference(a.segment.line, b.segment.line))
    return bool(rho <= COLLINEAR[0] and alpha <= COLLINEAR[1])


class WallReadings:
    """The readings of pre-stored surfaces waiting to correct the pose."""

    def __init__(self, expected: list[Surface], robot: RobotConfig) -> None:
        self.robot = robot
        self.expected = expected
        self.lines = {s.name: [o for o in expected if in_line(s, o)] for s in expected}
        self.pending: dict[str, list[Reading]] = {}
        self._fits: dict[str, tuple[tuple[Reading, ...], segments.Fit | None]] = {}
        self._surfaces = {s.name: s for s in expected}

    def surface_of(
        self, reading: Reading, explaining: Surface, C_pose: np.ndarray
    ) -> Surface | None:
        """The expected surface in line with `explaining` that the reading's foot lies on."""
        line = explaining.segment.line.facing(reading.axis)
        foot = reading.foot(line.n)
        n = line.n
        sigma = math.sqrt(
            float(n @ reading.Js @ C_pose @ reading.Js.T @ n) + self.robot.sonar_sigma**2
        )
        tolerance = FOOT_SIGMAS * sigma + FOOT_SLACK
        for surface in self.lines.get(explaining.name, []):
            if on_surface(foot, surface, tolerance):
                return surface
        return None

    def add(self, reading: Reading, surface: Surface) -> None:
        self.pending.setdefault(surface.name, []).append(reading)

    def due(self, t: float, window: PoseWindow) -> Iterator[Observation]:
        """The observations the waiting readings make by time t, each made when drawn,
        from the window as the observations drawn before it left it."""
        for name in sorted(self.pending):
            surface = self._surfaces[name]
            readings = self._current(name, window)
            form = self._form(name, readings, t)
            if form is None:
                self.pending[name] = readings
                continue
            del self.pending[name]
            self._fits.pop(name, None)
            line = surface.segment.line
            if form == "segment":
                fitted = self._fit(self._again(readings, window))
                if fitted is not None:
                    yield wall_segment(fitted, line, max(r.t for r in readings), name)
                continue
            for reading in readings:
                if window.holds(reading.index):
                    yield wall_range(
                        again(reading, window, self.robot), line, self.robot.sonar_sigma, name
                    )

    def _current(self, name: str, window: PoseWindow) -> list[Reading]:
        return [r for r in self.pending[name] if window.holds(r.index)]

    def _again(self, readings: list[Reading], window: PoseWindow) -> list[Reading]:
        return [again(r, window, self.robot) for r in readings if window.holds(r.index)]

    def _fit(self, readings: list[Reading]) -> segments.Fit | None:
        if len(readings) < 2:
            return None
        return segments.fit(readings, self.robot.sonar_half_angle, self.robot.sonar_sigma)

    def _waiting_fit(self, name: str, readings: list[Reading]) -> segments.Fit | None:
        """The fit of a surface's waiting readings as they were placed, fitted again only
        when they change."""
        kept = self._fits.get(name)
        if kept is not None and _same(kept[0], readings):
            return kept[1]
        fitted = self._fit(readings)
        self._fits[name] = (tuple(readings), fitted)
        return fitted

    def _form(self, name: str, readings: list[Reading], t: float) -> str | None:
        """ "segment", "range", or None while the readings should wait. A segment needs its
        readings SPAN apart along the surface and its normal found by them to within
        ALPHA_SIGMA, and linear enough (`_linear`): with less, its direction is a flat
        fit's noise, not the Gaussian its covariance describes."""
        if not readings:
            return None
        fitted = self._waiting_fit(name, readings) if _may_span(readings) else None
        if (
            fitted is not None
            and not fitted.square_on
            and 2 * fitted.segment.half_length >= SPAN
            and math.sqrt(fitted.C_ranges[1, 1]) <= ALPHA_SIGMA
            and _linear(fitted, readings)
        ):
            return "segment"
        if t - min(r.t for r in readings) >= HOLD:
            return "range"
        return None


def _may_span(readings: list[Reading]) -> bool:
    """Whether a segment fitted to the readings may be SPAN long: its feet lie along it as
    the sensor positions do (each foot is its position moved along the normal), so never
    further apart than the diagonal of the positions' bounding box (rounding aside, within
    SPAN_SLACK)."""
    xs, ys = zip(*(r.s.tolist() for r in readings), strict=True)
    return math.hypot(max(xs) - min(xs), max(ys) - min(ys)) + SPAN_SLACK >= SPAN


def _same(a: tuple[Reading, ...], b: list[Reading]) -> bool:
    """Whether two sequences hold the same readings (the objects), in order."""
    return len(a) == len(b) and all(x is y for x, y in zip(a, b, strict=True))


def _linear(fitted: segments.Fit, readings: list[Reading]) -> bool:
    """Whether the fit's rho is the Gaussian its covariance says: a direction error d moves
    the tangent condition of a reading of range r by r (1 - cos d) ~ r d^2 / 2, which the
    first-order covariance leaves out; at d = SIGMAS_2ND sigma of the direction and the
    longest range, that must stay within the rho's own sigma. Readings of a far surface
    spread little across the beam (the robot driving at it) fail, and go as ranges."""
    sigma_rho, sigma_alpha = np.sqrt(np.diag(fitted.C_ranges))
    longest = max(r.range for r in readings)
    return longest * (SIGMAS_2ND * sigma_alpha) ** 2 / 2 <= sigma_rho
