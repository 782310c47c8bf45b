"""Segments from sonar (§3.1-3.3): coherent readings fitted into a segment with covariance.

Readings of one surface are tangent to it: for a line n . (p - c) = rho with n pointing
away from the sensors, reading k (sensor at s_k, range r_k) has the residual
g_k = n . (s_k - c) + r_k - rho, zero when its circle touches the line; its foot
s_k + r_k n lies on the line. The fit minimises sum g_k^2 (total least squares on the feet
of the perpendiculars, the feet moving with n), Newton's method polishing the best of a grid
of normals across the beams' common window widened by WIDEN. About the feet's centroid c,
rho = 0 at the optimum. The window is not imposed on the optimum: the reading exists only
if the true normal lies within its beam, but clamping the estimate to the window would bias
it wherever the true normal lies near a beam's edge (the estimate is then no longer the
Gaussian its covariance describes); the window is a coherence test instead.

Its covariance is propagated to first order: with J the m x 2 Jacobian of g in (rho,
alpha), rows [-1, t . (s_k - c)], the fit moves by d(rho, alpha) = L dg, L = -(J^T J)^-1
J^T, where dg_k = dr_k + n . ds_k: range noise sigma_r on every reading, and the sensor's
position error ds_k = Js_k dX_k from the pose estimate of its instant, whose joint
covariance over the readings' instants the pose window holds. So
C = L (sigma_r^2 I) L^T + sum_ij G_i Sigma_ij G_j^T, G_i = sum over readings placed from
estimate i of L_k n^T Js_k.

Readings taken from places in line along the normal (one sensor as the robot drives
straight at a surface, or stands) say nothing of the direction beyond the beams: their fit
is `square_on`, its normal the middle of the beams' common window with the variance of a
uniform spread over it, and only rho fitted (rho = the mean of the tangent conditions).
They are found in line along the fitted normal or along the beams' middle: from places in
line along the beam, a normal tilted by phi to either side fits as well wherever
cos phi = -dr / |ds| (a depth change 2 cm short of 0.7 m of travel is a 14 deg tilt), so
the fitted direction there is the ranges' noise taken to second order, not the Gaussian
its first-order covariance describes.

Readings are coherent when the fitted normal lies within all their beams (allowing
SIGMAS standard deviations of its own and a slack for the heading's), and when their
residuals are those of range noise (chi-square of m - 2 degrees of freedom, m - 1 for a
square-on fit: the depths must follow the sensor's motion along the normal).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ronde.angles import wrap
from ronde.perception import small
from ronde.perception.lines import Line, Segment, normal, tangent
from ronde.perception.readings import Reading
from ronde.perception.window import PoseWindow

GRID = 16  # normals tried across the beams' common window before Newton's polish
WIDEN = math.radians(10.0)  # the search goes this far beyond the beams' common window
SIGMAS = 3.0
MIN_SPREAD = 0.05  # m: sensors closer than this along the surface find no direction
NEWTON_STEPS = 8
# chi-square 99 % quantiles for 1..10 degrees of freedom (scipy.stats.chi2.ppf(0.99, k))
CHI2_99 = (6.635, 9.210, 11.345, 13.277, 15.086, 16.812, 18.475, 20.090, 21.666, 23.209)


@dataclass(frozen=True)
class Fit:
    """A segment fitted to readings: the line about the feet's centroid, the extent of the
    feet, and how (rho, alpha) depends on the ranges (L) and on the window's poses (G)."""

    segment: Segment
    readings: tuple[Reading, ...]
    outside: float  # rad: how far the normal lies beyond the beams' common window
    square_on: bool  # the direction comes from the beams alone
    residuals: np.ndarray  # g_k at the optimum
    L: np.ndarray  # 2 x m: d (rho, alpha) / d g
    G: dict[int, np.ndarray]  # window index -> 2 x 3: d (rho, alpha) / d X_index
    C_ranges: np.ndarray  # L sigma_r^2 L^T

    @property
    def line(self) -> Line:
        return self.segment.line

    def chi2(self, sigma_r: float) -> float:
        return float(self.residuals @ self.residuals) / sigma_r**2


def window_of_normals(readings: Sequence[Reading], half_angle: float) -> tuple[float, float]:
    """The normals within every beam, [lo, hi] unwrapped about the first reading's axis;
    lo > hi when the beams share none."""
    reference = readings[0].axis
    offsets = [wrap(r.axis - reference) for r in readings]
    return reference + max(offsets) - half_angle, reference + min(offsets) + half_angle


Moments = tuple[float, float, float, float, float, float]


def _energy(alpha: float, moments: Moments) -> tuple[float, float, float]:
    """E(alpha) = sum g_k^2, g_k = n . u_k + dr_k, and its first two derivatives, from the
    sums of products of u_k = (x_k, y_k) and dr_k (n = (c, s), dn / d alpha = t = (-s, c)):
    E = sum g^2, E' = 2 sum g (t . u), E'' = 2 (sum (t . u)^2 - sum g (n . u))."""
    xx, xy, yy, xd, yd, dd = moments
    c, s = math.cos(alpha), math.sin(alpha)
    nn = c * c * xx + 2 * c * s * xy + s * s * yy  # sum (n . u)^2
    nd = c * xd + s * yd  # sum (n . u) dr
    energy = nn + 2 * nd + dd
    g_t = -c * s * xx + (c * c - s * s) * xy + c * s * yy - s * xd + c * yd  # sum g (t . u)
    tt = s * s * xx - 2 * c * s * xy + c * c * yy  # sum (t . u)^2
    return energy, 2 * g_t, 2 * (tt - nn - nd)


def _moments(s: np.ndarray, ranges: np.ndarray) -> Moments:
    """The sums of products of the sensors' offsets u_k = s_k - mean(s) = (x_k, y_k) and
    the ranges' dr_k = r_k - mean(r): xx, xy, yy, x dr, y dr, dr dr."""
    u = s - s.mean(axis=0)
    dr = ranges - ranges.mean()
    x, y = u[:, 0], u[:, 1]
    return tuple(float(v) for v in (x @ x, x @ y, y @ y, x @ dr, y @ dr, dr @ dr))


def _spread(alpha: float, moments: Moments, m: int) -> float:
    """The standard deviation of the sensors' positions along the tangent t of normal
    alpha: sqrt(sum (t . u_k)^2 / m), the u_k centred."""
    xx, xy, yy = moments[:3]
    c, s = math.cos(alpha), math.sin(alpha)
    return math.sqrt(max(s * s * xx - 2 * c * s * xy + c * c * yy, 0.0) / m)


def best_normal(moments: Moments, lo: float, hi: float) -> float:
    """The normal in [lo, hi] minimising sum g_k^2 (rho eliminated), from the readings'
    sums of products (`_moments`)."""
    grid = np.linspace(lo, hi, GRID).tolist() if hi > lo else [lo]
    alpha = min(grid, key=lambda a: _energy(a, moments)[0])
    for _ in range(NEWTON_STEPS):
        _, d1, d2 = _energy(alpha, moments)
        if d2 <= 0:
            break
        moved = min(max(alpha - d1 / d2, lo), hi)
        if abs(moved - alpha) < 1e-12:
            break
        alpha = moved
    return alpha


def fit(readings: Sequence[Reading], half_angle: float, sigma_r: float) -> Fit | None:
    """The segment the readings are tangent to; None for fewer than two readings, or for
    readings from places in line along the normal whose beams share no normal."""
    if len(readings) < 2:
        return None
    lo, hi = window_of_normals(readings, half_angle)
    middle = (lo + hi) / 2
    reach = max(hi - lo, 0.0) / 2 + WIDEN
    s = np.array([r.s for r in readings])
    ranges = np.array([r.range for r in readings])
    moments = _moments(s, ranges)
    alpha = best_normal(moments, middle - reach, middle + reach)
    if min(_spread(a, moments, len(readings)) for a in (alpha, middle)) < MIN_SPREAD:
        if lo > hi:
            return None
        return _square_on(readings, wrap(middle), (hi - lo) ** 2 / 12, sigma_r)
    outside = max(lo - alpha, alpha - hi, 0.0)
    alpha = wrap(alpha)
    n, t = normal(alpha), tangent(alpha)
    feet = s + ranges[:, None] * n  # each reading's foot s_k + r_k n
    c = feet.mean(axis=0)
    residuals = (s - c) @ n + ranges  # rho = 0 about the feet's centroid
    J = np.column_stack([-np.ones(len(readings)), (s - c) @ t])
    L = -small.inverse(J.T @ J) @ J.T
    return _fit(readings, alpha, c, feet, residuals, L, sigma_r**2 * (L @ L.T), outside, False)


def _square_on(readings: Sequence[Reading], alpha: float, var_alpha: float, sigma_r: float) -> Fit:
    """The fit of readings in line along the normal: rho alone, alpha given."""
    n = normal(alpha)
    feet = np.array([r.foot(n) for r in readings])
    c = feet.mean(axis=0)
    s = np.array([r.s for r in readings])
    residuals = (s - c) @ n + np.array([r.range for r in readings])
    m = len(readings)
    L = np.vstack([np.full(m, 1.0 / m), np.zeros(m)])  # rho = mean of the tangent conditions
    C = np.diag([sigma_r**2 / m, var_alpha])
    return _fit(readings, alpha, c, feet, residuals - residuals.mean(), L, C, 0.0, True)


def _fit(
    readings: Sequence[Reading],
    alpha: float,
    c: np.ndarray,
    feet: np.ndarray,
    residuals: np.ndarray,
    L: np.ndarray,
    C: np.ndarray,
    outside: float,
    square_on: bool,
) -> Fit:
    n, t = normal(alpha), tangent(alpha)
    G: dict[int, np.ndarray] = {}
    for k, r in enumerate(readings):
        block = np.outer(L[:, k], n @ r.Js)
        G[r.index] = G[r.index] + block if r.index in G else block
    along = (feet - c) @ t
    line = Line(c=c, rho=0.0, alpha=alpha, C=C)
    segment = Segment(line, float(along.min()), float(along.max()))
    return Fit(segment, tuple(readings), outside, square_on, residuals, L, G, C)


def covariance(fitted: Fit, window: PoseWindow) -> np.ndarray:
    """The fit's covariance with the pose estimates' uncertainty: C_ranges + G Sigma G^T."""
    indices = sorted(fitted.G)
    G = np.hstack([fitted.G[i] for i in indices])
    return fitted.C_ranges + G @ window.covariance(indices) @ G.T


def coherent(fitted: Fit, sigma_r: float, slack: float = 0.0) -> bool:
    """Whether one surface explains the readings: its normal within every beam, give or
    take SIGMAS sigma of its direction and `slack`, and the residuals those of range noise
    (chi-square of m - 2 degrees of freedom within its 99 % quantile; two readings always
    fit exactly)."""
    if fitted.outside > SIGMAS * math.sqrt(fitted.C_ranges[1, 1]) + slack:
        return False
    dof = len(fitted.readings) - (1 if fitted.square_on else 2)
    if dof <= 0:
        return True
    return fitted.chi2(sigma_r) <= CHI2_99[min(dof, len(CHI2_99)) - 1]
